# The legacy Segway RMP CAN protocol (RMP 200 / RMP 400 class), built only
# from its public implementations:
#   [L] libsegwayrmp, src/segwayrmp.cc (W. Woodall, BSD): SegwayRMP::move,
#       moveCounts, setOperationalMode, resetAllIntegrators, shutdown,
#       ParsePacket_, SetConstantsBySegwayType_ (rmp200/rmp400 constants),
#       and include/segwayrmp/segwayrmp.h (OperationalMode, ControllerGainSchedule);
#   [C] CARMEN, carmen-addons/segway/segwaycore.h and segwaycore.c
#       (SEGWAY_BITRATE BAUD_500K, SEGWAY_*_ID, segway_update_status,
#       segway_command, segway_kill).
# Nothing here is guessed: where the sources are silent (exact data lengths
# of the status frames) the profile does not require anything (a frame must
# only carry every byte its fields use). The `valid` ranges are RoboBIM's
# plausibility limits, not part of the protocol. The current RMP401 SDK
# (closed library) does not publish its CAN layout: write a profile from a
# bus capture for it (docs/chassis.md).
name: segway_rmp_legacy
description: Segway RMP 200/400 legacy CAN protocol (libsegwayrmp, CARMEN)
bitrate: 500000          # [C] SEGWAY_BITRATE BAUD_500K
byte_order: big          # [L] getShortInt(high, low), [C] (buffer[0] << 8) | buffer[1]
drive_modes: [tractor, balanced]

commands:
  motion:                # [L] move(): id 0x0413, bytes 0-1 velocity, 2-3 yaw rate, big-endian int16
    id: 0x0413
    length: 8            # [L] Packet data[0..7], [C] canWrite(..., message, 8, 0)
    fields:
      # [L] mps_to_counts_ = 332.0 (rmp200/rmp400); [C] clamps to +-1176 counts (SEGWAY_MAX_TV)
      velocity: {at: 0, type: int16, scale: 332.0, unit: m/s, valid: [-3.54, 3.54]}
      # [L] dps_to_counts_ = 7.8, "positive is left" (counter-clockwise, as REP-103);
      # [C] clamps to +-1024 counts (SEGWAY_MAX_RV): 1024 / 7.8 = 131.2 deg/s
      yaw_rate: {at: 2, type: int16, scale: 7.8, unit: deg/s, valid: [-131.2, 131.2]}
      # [L] configuration command in bytes 4-5, its value in bytes 6-7 (setMax*ScaleFactor,
      # setOperationalMode, ...); [C] segway_command(status_command, status_parameter)
      config_command:
        at: 4
        type: uint16
        values: {0: none, 10: max_velocity_scale, 11: max_acceleration_scale, 12: max_turn_scale,
                 13: gain_schedule, 14: current_limit_scale, 15: balance_lock, 16: operational_mode,
                 50: reset_integrators}
      config_value: {at: 6, type: uint16}
  shutdown:              # [L] shutdown(): "immediately shuts it down"; [C] segway_kill: 0x412
    id: 0x0412
    length: 8

status:                  # [L] "Messages come in order 0x0400, 0x0401, ... 0x0407"
  - name: cycle_start    # [L] 0x0400 first packet of a series (time stamp only)
    id: 0x0400
  - name: attitude       # [L][C] 0x0401: pitch, pitch rate, roll, roll rate / 7.8
    id: 0x0401
    fields:
      pitch: {at: 0, type: int16, scale: 7.8, unit: deg, valid: [-90, 90]}
      pitch_rate: {at: 2, type: int16, scale: 7.8, unit: deg/s}
      roll: {at: 4, type: int16, scale: 7.8, unit: deg, valid: [-90, 90]}
      roll_rate: {at: 6, type: int16, scale: 7.8, unit: deg/s}
  - name: wheel_speeds   # [L][C] 0x0402
    id: 0x0402
    fields:
      left_wheel_speed: {at: 0, type: int16, scale: 332.0, unit: m/s, valid: [-10, 10]}
      right_wheel_speed: {at: 2, type: int16, scale: 332.0, unit: m/s, valid: [-10, 10]}
      yaw_rate: {at: 4, type: int16, scale: 7.8, unit: deg/s}
      frame_counter: {at: 6, type: uint16, scale: 100, unit: s}   # [L] servo frames * 0.01 s
  - name: wheel_displacements   # [L] getInt / [C] (b2 << 24) | (b3 << 16) | (b0 << 8) | b1
    id: 0x0403
    fields:
      left_wheel_displacement: {bytes: [2, 3, 0, 1], type: int32, scale: 33215.0, unit: m}
      right_wheel_displacement: {bytes: [6, 7, 4, 5], type: int32, scale: 33215.0, unit: m}
  - name: body_displacements    # [L][C] 0x0404: fore/aft [counts/m], yaw [counts/rev]
    id: 0x0404
    fields:
      forward_displacement: {bytes: [2, 3, 0, 1], type: int32, scale: 33215.0, unit: m}
      yaw_displacement: {bytes: [6, 7, 4, 5], type: int32, scale: 112644.0, unit: rev}
  - name: motor_torques         # [L] 0x0405, torque_to_counts_ = 1094.0
    id: 0x0405
    fields:
      left_motor_torque: {at: 0, type: int16, scale: 1094.0, unit: N m}
      right_motor_torque: {at: 2, type: int16, scale: 1094.0, unit: N m}
  - name: mode_and_batteries    # [L] 0x0406; modes and schedules from segwayrmp.h
    id: 0x0406
    fields:
      operational_mode: {at: 0, type: int16, values: {0: disabled, 1: tractor, 2: balanced, 3: power_down}}
      gain_schedule: {at: 2, type: int16, values: {0: light, 1: tall, 2: heavy}}
      ui_battery_voltage: {at: 4, type: uint16, scale: 80.0, offset: 1.4, unit: V, valid: [0, 100]}  # raw * 0.0125 + 1.4
      base_battery_voltage: {at: 6, type: uint16, scale: 4.0, unit: V, valid: [0, 200]}           # raw / 4
  - name: commanded             # [L] 0x0407 ends each cycle; yaw rate / 1024 as libsegwayrmp reads it
    id: 0x0407
    cycle_end: true
    fields:
      commanded_velocity: {at: 0, type: int16, scale: 332.0, unit: m/s}
      commanded_yaw_rate: {at: 2, type: int16, scale: 1024.0, unit: deg/s}
  - name: motor_status          # [L] 0x0680: data[3] == 0x80 "Motors Enabled", else "E-Stopped"
    id: 0x0680
    fields:
      motors_enabled: {at: 3, type: uint8, equals: 0x80}

actions:
  # [L] setOperationalMode(tractor): config command 0x10, value 1 (with zero motion)
  enable:
    - {frame: motion, config_command: operational_mode, config_value: 1}
  # [L] setOperationalMode(disabled): value 0 ("must be disabled, tractor, or balanced")
  disable:
    - {frame: motion, config_command: operational_mode, config_value: 0}
  # RoboBIM's e-stop: zero motion and operational mode disabled (the frames above);
  # shutdown (0x0412) powers the base down and is not used for a resettable stop.
  estop:
    - {frame: motion, config_command: operational_mode, config_value: 0}
  # [L] resetAllIntegrators(): config command 0x32 with values 1, 2, 4, 8
  reset_integrators:
    - {frame: motion, config_command: reset_integrators, config_value: 0x01}
    - {frame: motion, config_command: reset_integrators, config_value: 0x02}
    - {frame: motion, config_command: reset_integrators, config_value: 0x04}
    - {frame: motion, config_command: reset_integrators, config_value: 0x08}
