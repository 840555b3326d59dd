# 80 ms of latency between the leader and the pipeline, and a JointLeadCompensator in the pipeline to cancel it
# (lead_s 0 as loaded; tune_test.sh tunes it). The smooth synthetic leader is sampled every tick, so the velocity
# filter can run at 15 Hz.
stream: synthetic:upstream
pipeline: ../scenarios/pipelines/so101_joint_lead.yaml
set: [lead.velocity_cutoff_hz=15]
duration: 6
device-delay: 0.08
