# A loop closure accepted by robobim/Slam (/slam/loop_closure): a new scan
# node matched an earlier submap and the match passed every check (score,
# no ambiguous second peak, fits the accumulated uncertainty, confirmed,
# small residual after optimisation). The mission's "mixed loop closure"
# end condition reads near_earlier_pose.
Header header                        # stamp: the node's time; frame_id: map
int32 node_id                        # the new node
int32 submap_id                      # the earlier submap
int32 submap_node_id                 # first node of that submap (its frame's anchor)
geometry_msgs/Pose2D relative        # the node's pose in the submap frame (the constraint)
float64 score                        # correlative match score (mean probability, 0.1 .. 0.9)
float64 second_score                 # best distinct second peak (0: none above the ambiguity ratio)
geometry_msgs/Pose2D correction      # change of the node's pose in map by the closure
float64 travelled                    # [m] path since the submap's last node
bool near_earlier_pose               # the robot is within ~near_earlier_distance of the submap's nodes
float64 distance_to_earlier          # [m] to the closest node of that submap
