# tb::kinematics -- the URDF kinematic model (kin::Model), its workspace (kin::Data), forward kinematics and
# Jacobians. urdfdom (and the TinyXML it exports) stays PRIVATE: no urdfdom type appears in our headers.
find_package(urdfdom REQUIRED CONFIG)

add_library(tb_kinematics
  forward_kinematics.cc
  model.cc
  urdf_loader.cc
)
add_library(tb::kinematics ALIAS tb_kinematics)
target_link_libraries(tb_kinematics PUBLIC tb::core Eigen3::Eigen PRIVATE urdfdom::urdfdom_model)
tb_configure_target(tb_kinematics)
