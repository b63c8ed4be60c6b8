# State of one health monitor of the MON lane.

string name             # over_speed, over_current, currents_consistency,
                        # mechanical_consistency, position_deviation, over_temperature
float64 value           # the monitored quantity, in its own unit
float64 limit           # its symptom threshold
bool symptom
uint32 counter          # persistence counter now
uint32 counter_limit    # count at which the fault is confirmed
bool confirmed          # latched
bool stale              # input missing, late or non-finite (monitor node)
