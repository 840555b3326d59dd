#pragma once

// Inside sim/mujoco only (it includes MuJoCo): which actuators are position servos on a joint.

#include <mujoco/mujoco.h>

namespace tb::sim::internal {

/// Whether actuator `a` of `m` is a position servo on a joint: fixed gain kp and affine bias [0, -kp, -kv] (a
/// <position> actuator, or a <general> one written that way to carry kv), with a joint transmission.
inline bool IsJointPositionActuator(const mjModel* m, int a) {
  const mjtNum* gain = m->actuator_gainprm + a * mjNGAIN;
  const mjtNum* bias = m->actuator_biasprm + a * mjNBIAS;
  return m->actuator_gaintype[a] == mjGAIN_FIXED && m->actuator_biastype[a] == mjBIAS_AFFINE && bias[0] == 0 &&
         bias[1] == -gain[0] && m->actuator_trntype[a] == mjTRN_JOINT;
}

}  // namespace tb::sim::internal
