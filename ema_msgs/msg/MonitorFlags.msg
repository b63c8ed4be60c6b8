# All health monitors of one lane, the detected fault and the reaction to it.

std_msgs/Header header
string source                               # "mon_lane" in the twin; the node name in ema_monitor
ema_msgs/MonitorState[] monitors
bool fault_detected
string first_monitor                        # name of the monitor that confirmed first; "" if none
builtin_interfaces/Time fault_detected_stamp
bool inverter_enabled
bool damper_active
bool brake_commanded
bool brake_engaged
