// Poison header: a ROS-free core (src/<module>/ outside its nodelets and
// tools) included <ros/console.h>. Cores take and return core types; message and
// parameter conversion belongs in src/ros/ (include/robobim/ros/). See
// cmake/robobim.cmake, robobim_enforce_core_split().
#error "ROS header <ros/console.h> included in a ROS-free core target: move the ROS code to src/ros or a nodelet"
