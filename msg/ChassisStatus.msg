# State of the chassis driver (robobim/ChassisDriver, docs/chassis.md),
# published at the status rate (each status cycle) and at 2 Hz while no
# status arrives. header.stamp: ROS time of the cycle's last frame.

# Modes (robobim::chassis::Mode)
uint8 DISCONNECTED=0   # no status from the chassis
uint8 DISABLED=1       # status arrives, the base is held (zero commands)
uint8 ENABLED=2        # explicitly enabled: cmd_vel is forwarded (limited)
uint8 ESTOP=3          # latched e-stop; only ~reset clears it
uint8 FAULT=4          # latched fault; only ~reset clears it

# Fault bits (latched with FAULT, cleared by ~reset)
uint32 FAULT_STATUS_TIMEOUT=1   # status frames missing > status_timeout
uint32 FAULT_TRANSPORT=2        # serial port / CAN socket lost
uint32 FAULT_BUS_OFF=4          # CAN controller bus-off
uint32 FAULT_CHASSIS=8          # the chassis left its drive mode or reports its motors off
uint32 FAULT_ENABLE_TIMEOUT=16  # the chassis did not confirm the enable

Header header
uint8 mode
string mode_name
string reason             # why the driver is in this mode (fault text, e-stop source)
bool enabled              # mode == ENABLED and the chassis confirmed its drive mode
bool estop                # e-stop latched
bool estop_input          # the e-stop topic holds it asserted (reset refused)
uint32 faults
string fault_names
bool link                 # status frames fresh
string transport          # slcan:/dev/ttyACM0 | socketcan:can0
string chassis_mode       # operational mode the chassis reports (profile's name), "" = none
bool motors_enabled       # as the chassis reports (true when the profile has no such flag)
float32 battery_voltage   # [V] base battery (NaN = not reported)
float32 ui_battery_voltage  # [V] (NaN = not reported)
float32 left_wheel_speed  # [m/s] as reported
float32 right_wheel_speed # [m/s]
float32 cmd_linear        # [m/s] last valid cmd_vel
float32 cmd_angular       # [rad/s]
float32 sent_linear       # [m/s] on the bus after the limits
float32 sent_angular      # [rad/s]
bool limited              # a limit changed the last command
uint64 frames_received
uint64 frames_sent
uint64 frames_malformed   # corrupt lines, wrong length, wrong identifier format
uint64 frames_out_of_range
uint64 frames_unknown     # identifiers not in the profile
