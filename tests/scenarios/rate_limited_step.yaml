# The step leader (synthetic:step: a jump on every joint) through a JointRateLimiter of 2 rad/s: the command moves
# at most 0.02 rad per tick, so no command step counts as a jump (a per-tick step over 0.05 rad).
stream: synthetic:step
pipeline: pipelines/so101_joint_rate_limited.yaml
duration: 4
pass:
  - scores.joints.shoulder_pan.command_jumps == 0
  - scores.joints.elbow_flex.command_jumps == 0
  - scores.joints.wrist_flex.command_jumps == 0
