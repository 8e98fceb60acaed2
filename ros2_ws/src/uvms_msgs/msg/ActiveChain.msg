# The closed kinematic chain and partition guidance must solve.
# Published latched (transient_local, reliable, depth 1) on /uvms/active_chain.
# Columns of the network matrix N (Davies' method, N qdot = 0) follow
# variable_names; the circuit matrix B has one row per independent circuit.

std_msgs/Header header
uint32 revision                  # incremented at every repartitioning or reconfiguration
string scenario_name             # the scenario's name (its `name` key)
string scenario_file             # path of the scenario file the mission loaded
uint8 screw_system_dimension     # lambda: 3 for planar scenes, 6 for spatial scenes
string[] variable_names          # ordered chain variables (joint names), length F
string[] subchain_of_variable    # sub-chain each variable belongs to, length F
string[] subchain_names          # sub-chains of the scene in composition order
string[] active_subchains        # sub-chains of the active (composed) chain, composition order
uint32 circuit_count             # l, number of independent circuits
int8[] circuit_matrix            # B, row-major l x F, entries -1, 0 or 1
bool[] primary_mask              # true where the variable is primary (imposed), length F
float64[] weights                # weighted pseudo-inverse weight per variable, length F
float64[] clik_gains             # closed-loop IK gain per variable (1/s), 0 when not controlled
# Smooth switching: the weights blend geometrically from initial_weights to weights,
# w(t) = w0^(1-s) w1^s with s the quintic smoothstep of (t - start) / duration,
# over weight_blend_duration s of sim time from weight_blend_start (s). Duration 0: no blend.
float64[] initial_weights        # weights at the start of the blend, length F (empty when no blend)
float64 weight_blend_start       # s, sim time the blend starts (the revision's first tick)
float64 weight_blend_duration    # s, 0 when the weights apply at once
# Reconfiguration: virtual chains added at run time (obstacle chain o, a joining UVMS's grasp),
# in the order they were added; their variables are in variable_names under their sub-chain.
string[] added_chain_names
string[] added_chain_kinds       # obstacle | task | grasp
string[] added_chain_bases       # base link: world, <chain> (its end) or <chain>:<k> (its link k)
string[] added_chain_ends        # end link of a closing chain, '' for an open chain
geometry_msgs/Pose[] added_chain_mounts  # one per chain: the base offset, position (m) and orientation
