# tb::render tests (label render): offscreen frames through OSMesa and EGL, PNG, a golden image, MP4 video.
# stb (stb_image, to read the golden PNG) and libav (to decode the MP4) are the libraries sim/render uses.
tb_add_test(render_tests
  SOURCES render_test.cc video_test.cc
  LIBS tb::render tb::sim PkgConfig::TB_STB PkgConfig::TB_LIBAV
  LABELS render)
