# tb::render -- offscreen rendering (MuJoCo's mjr on OSMesa or EGL), PNG frames and MP4 video: the only target that
# touches GL.
# No GL library is linked: gl_context.cc dlopens the one backend a process uses (see gl_context.h for why). The GL
# and EGL headers are only read for their types.
find_package(mujoco REQUIRED CONFIG)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TB_STB REQUIRED IMPORTED_TARGET GLOBAL stb)  # GLOBAL: the render tests use it too
# libav for MP4/H.264 (GLOBAL: the video test decodes with it).
pkg_check_modules(TB_LIBAV REQUIRED IMPORTED_TARGET GLOBAL libavcodec libavformat libavutil libswscale)
find_package(Threads REQUIRED)

add_library(tb_render
  gl_context.cc
  png.cc
  renderer.cc
  video_writer.cc
)
add_library(tb::render ALIAS tb_render)
target_link_libraries(tb_render PUBLIC tb::sim
  PRIVATE mujoco::mujoco PkgConfig::TB_STB PkgConfig::TB_LIBAV Threads::Threads ${CMAKE_DL_LIBS})
tb_configure_target(tb_render)
