# Episode metadata (topic /telemoma/episode, latched): written when the episode starts (outcome
# "recording") and again when it ends; the last message of a bag is the final word.
Header header
uint32 index                  # episode counter within the recording directory
string outcome                # recording | success | failure | interrupted
string robot
string task
string operator
string metadata_json          # everything else (config text, devices, counts, rates, flags): JSON
