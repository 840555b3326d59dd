# devices/ -- the leader-device layer (SO-101 serial driver, emulated bus, MCAP record/replay) arrives with its own
# issue. It will depend on tb::core only (the JointStateFrame in retarget/core/joint_state.h), never on the graph.
