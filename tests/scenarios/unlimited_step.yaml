# The same step leader without the rate limiter: its jumps reach the command, so the criteria that
# rate_limited_step.yaml passes must fail here.
expect: fail
stream: synthetic:step
duration: 4
pass:
  - scores.joints.shoulder_pan.command_jumps == 0
  - scores.joints.elbow_flex.command_jumps == 0
  - scores.joints.wrist_flex.command_jumps == 0
