# Operating state of one system of the scene (a UVMS: vehicle and its arms).
# The mission node decides it from the scenario's guards; the partition and
# the chain of the scene follow from the states of all systems.

uint8 STATIONARY=0           # vehicle held, arms solve the task
uint8 MOBILE=1               # vehicle variables secondary (weighted pseudo-inverse)
uint8 JOINT_FAULT=2          # one or more joints locked, imposed as primary constants
uint8 COLLISION_AVOIDANCE=3  # obstacle virtual chain active
uint8 HOLD=4                 # safe hold: every reference frozen at its last value
uint8 COOPERATIVE=5          # system joined to others through a shared object

string system                # system name, e.g. "uvms1"
uint8 state                  # one of the constants above
string state_name            # the scenario's name of that state (e.g. "stationary")
uint8[] conditions           # every state constant whose guard holds now (they compose)
string reason                # why the system is in this state, human readable
string[] locked_joints       # chain variable names locked by a fault
builtin_interfaces/Time since # when this state was entered
