# Operating state of every system of the scene. Published latched
# (transient_local, reliable, depth 1) on /uvms/operating_state.

std_msgs/Header header
uint32 chain_revision          # revision of the active chain this state selected
SystemOperatingState[] systems
