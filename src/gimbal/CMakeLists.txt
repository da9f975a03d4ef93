# gimbal: the firmware's shared C modules (protocol, controller, app, plant),
# the ROS-free host driver core and the robobim/GimbalDriver nodelet.
set(GIMBAL_FW ${PROJECT_SOURCE_DIR}/firmware/stm32_gimbal)

# The same C99 sources as the firmware. -ffp-contract=off as in the firmware
# build: no fused multiply-add, so floats decode identically on both ends.
function(robobim_gimbal_c_library name)
  add_library(${name} STATIC ${ARGN})
  set_target_properties(${name} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                                           POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${name} PRIVATE -ffp-contract=off)
  install(TARGETS ${name} ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
endfunction()

robobim_gimbal_c_library(robobim_gimbal_protocol ${GIMBAL_FW}/protocol/gimbal_protocol.c)
target_include_directories(robobim_gimbal_protocol PUBLIC ${GIMBAL_FW}/protocol)

robobim_gimbal_c_library(robobim_gimbal_control
  ${GIMBAL_FW}/control/gimbal_control.c
  ${GIMBAL_FW}/control/gc_blocks.c
  ${GIMBAL_FW}/control/gc_watchdog.c)
target_include_directories(robobim_gimbal_control PUBLIC ${GIMBAL_FW}/control)

# Plant model of the axis (motor, load, encoder), for tests and the simulator.
robobim_gimbal_c_library(robobim_gimbal_plant ${GIMBAL_FW}/sim/plant.c)
target_include_directories(robobim_gimbal_plant PUBLIC ${GIMBAL_FW}/sim)
target_link_libraries(robobim_gimbal_plant PUBLIC robobim_gimbal_control)

# The firmware's communication layer (protocol <-> controller).
robobim_gimbal_c_library(robobim_gimbal_app ${GIMBAL_FW}/app/gimbal_app.c)
target_include_directories(robobim_gimbal_app PUBLIC ${GIMBAL_FW}/app)
target_link_libraries(robobim_gimbal_app PUBLIC robobim_gimbal_protocol robobim_gimbal_control)

# Host driver core: serial port, clock sync, link state machine, virtual MCU.
add_library(robobim_gimbal
  serial_port.cpp
  clock_sync.cpp
  protocol.cpp
  gimbal_link.cpp
  virtual_mcu.cpp)
target_link_libraries(robobim_gimbal PUBLIC robobim_gimbal_protocol
                      PRIVATE robobim_gimbal_app robobim_gimbal_plant util pthread)
target_include_directories(robobim_gimbal PRIVATE ${GIMBAL_FW}/control)
install(TARGETS robobim_gimbal
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

add_library(robobim_gimbal_nodelet gimbal_driver_nodelet.cpp joint_sweep_nodelet.cpp)
target_link_libraries(robobim_gimbal_nodelet robobim_gimbal robobim_ros ${catkin_LIBRARIES})
add_dependencies(robobim_gimbal_nodelet ${catkin_EXPORTED_TARGETS} ${PROJECT_NAME}_generate_messages_cpp)
if(TARGET ${PROJECT_NAME}_gencfg)  # GimbalDriverConfig.h from cfg/GimbalDriver.cfg
  add_dependencies(robobim_gimbal_nodelet ${PROJECT_NAME}_gencfg)
endif()
install(TARGETS robobim_gimbal_nodelet
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

catkin_install_python(PROGRAMS ${PROJECT_SOURCE_DIR}/nodes/gimbal_qemu_node.py
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# CLI: a virtual gimbal MCU on a pty, and a protocol line helper.
robobim_add_tool(gimbal_vmcu tools/gimbal_vmcu_tool.cpp LIBS robobim_gimbal)
robobim_add_tool(gimbal_line tools/gimbal_line_tool.cpp LIBS robobim_gimbal)

robobim_add_bench(gimbal ${PROJECT_SOURCE_DIR}/bench/src/bench_gimbal.cpp
  LIBS robobim_gimbal robobim_gimbal_control robobim_gimbal_plant robobim_gimbal_protocol)

if(CATKIN_ENABLE_TESTING)
  robobim_add_gtest(test_gimbal_protocol ${PROJECT_SOURCE_DIR}/test/unit/test_gimbal_protocol.cpp
                    ${GIMBAL_FW}/tests/golden.c
                    LIBS robobim_gimbal robobim_gimbal_protocol)
  target_include_directories(test_gimbal_protocol PRIVATE ${GIMBAL_FW}/tests)
  robobim_add_gtest(test_gimbal_faults ${PROJECT_SOURCE_DIR}/test/unit/test_gimbal_faults.cpp
                    LIBS robobim_gimbal robobim_gimbal_control ROS)
  if(TARGET test_gimbal_faults)
    add_dependencies(test_gimbal_faults ${PROJECT_NAME}_generate_messages_cpp)
  endif()
  robobim_add_gtest(test_gimbal_clock_sync ${PROJECT_SOURCE_DIR}/test/unit/test_gimbal_clock_sync.cpp
                    LIBS robobim_gimbal)
  robobim_add_gtest(test_gimbal_link ${PROJECT_SOURCE_DIR}/test/unit/test_gimbal_link.cpp
                    LIBS robobim_gimbal util pthread TIMEOUT 300)
  robobim_add_rostest(test/integration/gimbal_driver.test TIMEOUT 300)
  robobim_add_rostest(test/integration/gimbal_qemu.test TIMEOUT 400)
endif()
