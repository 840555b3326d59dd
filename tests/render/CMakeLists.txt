# tb::render tests (label render): offscreen frames through OSMesa and EGL, PNG, a golden image, MP4 video.
# stb (stb_image, to read the golden PNG) and libav (to decode the MP4) are the libraries sim/render uses.
tb_add_test(render_tests
  SOURCES render_test.cc video_test.cc
  LIBS tb::render tb::sim PkgConfig::TB_STB PkgConfig::TB_LIBAV
  LABELS render)

# report.html in a headless chromium: no console messages, the video's duration, the plots; a screenshot is kept in
# the build tree (tests/render/artefacts/report_html.png). release_only (tests/CMakeLists.txt, tune): our part is one
# `run --plots --video`, which run_smoke runs sanitized too; the rest is chromium, which is not sanitized.
add_test(NAME report_html
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report_html_test.sh $<TARGET_FILE:teleopbench> ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/artefacts)
set_tests_properties(report_html PROPERTIES LABELS "render;release_only" TIMEOUT 300)
