# Telemetry of the gimbal axis (MCU or simulator). header.stamp is the MCU
# sample time mapped to ROS time by the driver's offset-and-drift estimate
# (never the arrival time); header.frame_id is "gimbal_base".

# Modes, identical to GimbalCommand.
uint8 DISABLED=0
uint8 HOLD=1
uint8 ANGLE=2
uint8 VELOCITY=3
uint8 SWEEP=4

# Fault bits (bitmask in `faults`). Bits 0-15 are raised by the controller
# (firmware or simulator), bits 16-31 by the host driver.
uint32 FAULT_COMMAND_TIMEOUT=1       # no command within the timeout: HOLD, then DISABLED (latched)
uint32 FAULT_HARD_LIMIT=2            # angle beyond the hard trip limit (latched)
uint32 FAULT_ENCODER_JUMP=4          # implausible encoder step between two samples (latched)
uint32 FAULT_ENCODER_STALE=8         # encoder count frozen while the motor is driven (latched)
uint32 FAULT_WATCHDOG_RESET=16       # last reset was caused by the independent watchdog
uint32 FAULT_CONTROL_OVERRUN=32      # a control tick missed its deadline
uint32 FAULT_CLOCK_FALLBACK=64       # HSE did not start, running on HSI
uint32 FAULT_INTERNAL=128            # non-finite controller state or invalid parameters (latched)
uint32 FAULT_ALIGN=256               # electrical alignment on the first arm failed (latched)
uint32 FAULT_LINK_DOWN=65536         # host: serial link lost or silent
uint32 FAULT_VERSION_MISMATCH=131072 # host: protocol version handshake failed
uint32 FAULTS_TRIP=399               # the latched faults above: they disarm until an explicit arm

Header header
uint8 mode
bool armed
float64 angle              # [rad] measured joint angle (encoder, zero offset applied)
float64 velocity           # [rad/s] measured joint rate
float64 angle_setpoint     # [rad] outer-loop position setpoint
float64 velocity_setpoint  # [rad/s] inner-loop velocity setpoint
float32 motor_command      # [-1, 1] normalised inner-loop output (voltage fraction)
uint32 faults              # bitmask of FAULT_* above
uint64 mcu_time_us         # [us] MCU clock at the sample (0 in the simulator's model)
string reset_cause         # MCU reset cause reported at boot ("power", "watchdog", "software", "pin", "sim")
