# Thesis §7.1.1 (same vehicle, arm, initial configuration and task) for a realtime run on a vehicle or
# the fake controller, with the bridge's default parameters (config/bridge.yaml). The thesis's CLIK
# gains of 100 1/s close the loop on one 10-ms tick of a kinematic simulation; behind a controller that
# reports its joints 5 to 20 ms late and follows with a 0.05-s lag, that loop oscillates. Here the
# tick is 5 ms (200 Hz) and the gains 20 1/s, as for the BlueROV2 example.
extends: package://uvms_core/scenarios/7.1.1.yaml
name: "7.1.1 straight-line task, stationary vehicle, realtime gains"
time: {step: 0.005, duration: 32.0, integrator: euler}
clik_gains: {q_t1: 20.0, q_t2: 20.0, q_t3: 20.0}   # K_p of Eqs. 7.2-7.3 (1/s)
