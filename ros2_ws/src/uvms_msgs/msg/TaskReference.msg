# Task reference q_d, qdot_d of the primary variables at one stage time of a step.
# Published on /uvms/task_reference (reliable, volatile); header.stamp is the sample time.
# chain_revision names the active chain whose partition the sample belongs to: guidance
# integrates a step only with samples of the revision it has adopted.

std_msgs/Header header
uint32 chain_revision            # revision of /uvms/active_chain these primaries come from
string[] name                    # primary variables, column order of the active chain
float64[] position               # q_d (m or rad)
float64[] velocity               # qdot_d (m/s or rad/s)
