# Motor phase currents, dq currents and voltages of the EMA's PMSM, as the COM lane sees them.

std_msgs/Header header
float64 ia              # measured phase currents [A]
float64 ib
float64 ic
float64 id              # dq currents as the COM lane computes them [A]
float64 iq
float64 id_ref          # current-loop references [A]
float64 iq_ref
float64 vd              # dq voltages applied to the motor [V]
float64 vq
bool inverter_enabled
bool damper_active
