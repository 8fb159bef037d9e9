# /telemoma/status: the teleop node's state, published every control tick (and at least at 10 Hz).
Header header
string node                 # the node's resolved name
string robot                # tiago, hsr or fetch
string config               # the device assignment in force (file path, or the parameter it came from)
float32 nominal_rate_hz     # the configured control rate
float32 rate_hz             # the measured control rate over the last second
uint64 ticks                # control ticks since the session started
uint64 overruns             # ticks that missed their deadline
bool estopped               # the e-stop latch: nothing moves until a reset
string estop_source         # who latched it (a device, or the /telemoma/estop service)
float32 latency_ms          # device sample -> robot command, smoothed (-1 = no command yet)
PartStatus[] parts          # every part of the robot
string recording            # the bag being recorded, "" when not recording
