# tb::render tests (label render): offscreen frames through OSMesa and EGL, PNG, a golden image.
# stb (stb_image, to read the golden PNG) comes with Debian's libstb, as for sim/render.
tb_add_test(render_tests
  SOURCES render_test.cc
  LIBS tb::render tb::sim PkgConfig::TB_STB
  LABELS render)
