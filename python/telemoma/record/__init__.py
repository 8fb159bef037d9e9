"""Recording teleoperation sessions as demonstration datasets.

A session with `--record DIR` writes one ROS 1 bag per episode into DIR, in a recorder process:
the consolidated action and the observation of every tick (telemoma_msgs/Action, Observation), every
device's raw stream on `/telemoma/raw/<kind>/...` (what `source: bag` replays), the robot's camera
streams, /tf, /joint_states and the episode's metadata (telemoma_msgs/Episode). Modules:

- topics: topic names and the message types a recording may hold (type name + md5);
- convert: channel actions/observations -> telemoma_msgs messages;
- writer: the bag-writer thread with its bounded queue (flushes every 0.5 s; a full disk stops it);
- child: the recorder process (camera/tf/joint-state subscriptions, tick conversion, the BagWriter);
- link: the control process's side of it (bounded queue, pipe, drops counted and logged);
- session: the episode state machine and taps of one recorded session;
- control: episode requests from ROS services, devices and the terminal;
- repair: unfinished bags (a killed recorder) reindexed and marked `interrupted`;
- bagread: reading a recorded episode back as data (rosbags; only expected types);
- export/: robomimic HDF5 and LeRobot v3 datasets; replay: an episode sent back to a robot.
"""
