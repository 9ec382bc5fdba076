"""The half and full car's records: the ride block of its parameter vector, its state row,
running metrics, work row and quantities (the output row), declared once; the period's steps
(:mod:`.body_period`) and the environment's batch read them by name, as the quarter car's
read :mod:`mr_suspension_env.base.records`."""

from __future__ import annotations

from mr_suspension_env.base.records import MAX_SECTIONS, offsets
from mr_suspension_env.vehicle import body
from mr_suspension_env.vehicle.body import BODY_SIZE, LOAD_SIZE, MAX_CORNERS, ROAD_SIZE, X_SIZE

C4 = MAX_CORNERS

#: The reward terms of the half and full car, in the order of :data:`RIDE` ``weights``, and
#: their default weights. Each is -weight x its mean over the period's samples of: comfort,
#: the seat's Wk-weighted vertical acceleration squared [(m/s^2)^2]; pitch_comfort and
#: roll_comfort, the We-weighted pitch and roll accelerations times their axis factors,
#: squared (the three sum to the square of ISO 2631-1's vibration total value); rattle, the
#: corners' mean of (deflection / 20 mm)^2; road_holding, the corners' mean of (dynamic tyre
#: load / 30 % of the static)^2; energy, the coils' power over their largest (not squared).
TERMS = ("comfort", "pitch_comfort", "roll_comfort", "rattle", "road_holding", "energy")
WEIGHTS = {"comfort": 1.0, "pitch_comfort": 1.0, "roll_comfort": 1.0, "rattle": 0.3,
           "road_holding": 0.3, "energy": 0.0}  # fmt: skip
REFERENCES = {"rattle": 0.02, "road_holding": 0.3}

#: The ride block after the vehicle block in the car's vector ``b``: the road's speed [m/s]
#: and grid step [m]; the We filter's sections; the rotational axis factors [m/rad]; the
#: reward terms' weights and references (rattle [m], road holding [of the static load],
#: energy [W]); the gyro's white noise [rad/s].
RIDE, RIDE_SIZE = offsets(
    "Ride",
    ("speed", 1),
    ("dx", 1),
    ("we_count", 1),
    ("we_sos", 6 * MAX_SECTIONS),
    ("pitch_factor", 1),
    ("roll_factor", 1),
    ("weights", len(TERMS)),
    ("rattle_reference", 1),
    ("road_holding_reference", 1),
    ("energy_reference", 1),
    ("gyro_noise", 1),
)
R0 = BODY_SIZE  # where the ride block starts in b

#: The running episode metrics of a car: sums of the seat's vertical acceleration squared
#: (plain, Wk-weighted, and its fourth power for the VDV), of the We-weighted pitch and roll
#: accelerations squared, of the coils' power, of the corner samples outside the damper
#: model's domain; the action clips; the samples; per corner the sums of deflection^2 and
#: dynamic tyre load^2, the largest |deflection|, the lift-offs and bump-stop contacts and
#: the flags that count their entries; the filters' states.
BM, BM_SIZE = offsets(
    "BodyMetrics",
    ("seat_acc2", 1),
    ("seat_aw2", 1),
    ("seat_aw4", 1),
    ("pitch_we2", 1),
    ("roll_we2", 1),
    ("power", 1),
    ("outside", 1),
    ("clips", 1),
    ("samples", 1),
    ("d2", C4),
    ("tyre2", C4),
    ("max_deflection", C4),
    ("lift_offs", C4),
    ("contacts", C4),
    ("airborne", C4),
    ("in_bump", C4),
    ("wk", 2 * MAX_SECTIONS),
    ("we_pitch", 2 * MAX_SECTIONS),
    ("we_roll", 2 * MAX_SECTIONS),
)

#: A corner's sensors, and the gyro's rates: the sensors' offsets in the state row.
SENSOR, SENSOR_SIZE = offsets("CornerSensors", ("body", 1), ("wheel", 1), ("height", 1))
GYRO, GYRO_SIZE = offsets("Gyro", ("pitch", 1), ("roll", 1))

#: A car's state row: the car's state (:data:`~mr_suspension_env.vehicle.body.X`), each
#: coil's actual current [A], the time [s], the running metrics, the sensors' offsets of this
#: episode (per corner, :data:`SENSOR`: body and wheel accelerometer [m/s^2], height [m]; the
#: gyro's pitch and roll rates [rad/s], :data:`GYRO`) and each height sensor's last reading
#: [m]; corner c's damper states follow at BS_SIZE + c k.
BS, BS_SIZE = offsets(
    "BodyState",
    ("x", X_SIZE),
    ("current", C4),
    ("time", 1),
    ("metrics", BM_SIZE),
    ("sensor_bias", C4 * SENSOR_SIZE),  # each corner's (SENSOR)
    ("gyro_bias", GYRO_SIZE),
    ("sensor_last", C4),
)
#: Columns of the per-car key array: the sensors' noise key, the readings taken.
BK_SENSOR, BK_READINGS, BK_SIZE = 0, 1, 2
#: Normal pairs of the sensor stream per reading: two per corner, one for the gyro.
READING_PAIRS = 2 * C4 + 1

#: The car's work row (``work[n, 0]``): the state at a step's start, a stage's state, the
#: state's rates at the four stages, the accelerations, each corner's damper force, road
#: (elevation, velocity), (bump stop, tyre load), command, current at the period's start and
#: at the stage, domain flag and excess; the reward terms' sums.
BW, BW_SIZE = offsets(
    "BodyWork",
    ("x0", X_SIZE),
    ("xs", X_SIZE),
    ("k", 4 * X_SIZE),
    ("acc", body.COORDINATES),
    ("force", C4),
    ("road", C4 * ROAD_SIZE),  # each corner's (vehicle.body.ROAD)
    ("loads", C4 * LOAD_SIZE),  # each corner's (vehicle.body.LOAD)
    ("command", C4),
    ("i0", C4),
    ("current", C4),
    ("outside", C4),
    ("excess", C4),
    ("clipped", 1),  # 1 if an action of the period was clipped
    ("terms", len(TERMS)),
)

#: The quantities of a car at the end of a period (the output row's columns from 0): per
#: corner (the corners in order, MAX_CORNERS each; a half car's last two are 0) the
#: deflection [m] and its rate [m/s], the tyre deflection z_u - z_r [m], the wheel's velocity
#: [m/s] and acceleration [m/s^2], the body's vertical velocity [m/s] and acceleration [m/s^2]
#: over the corner, the damper force [N, damper axis], the tyre load [N] and the dynamic tyre
#: load (of the static), the coil's current and command [A], the damper's domain flag and
#: excess, and what the sensors read; the body's heave [m], pitch and roll [rad], their rates
#: and accelerations, the seat's vertical acceleration [m/s^2], its Wk-weighted value and the
#: We-weighted pitch and roll accelerations [rad/s^2] (the running filters' outputs), the
#: gyro's readings [rad/s]; the clip flag and the time [s]; then the reward and its terms.
BQ, BQ_SIZE = offsets(
    "BodyQuantities",
    ("suspension_deflection", C4),
    ("suspension_velocity", C4),
    ("tyre_deflection", C4),
    ("wheel_velocity", C4),
    ("wheel_acceleration", C4),
    ("body_velocity", C4),
    ("body_acceleration", C4),
    ("damper_force", C4),
    ("tyre_force", C4),
    ("dynamic_tyre_load", C4),
    ("current", C4),
    ("command", C4),
    ("out_of_domain", C4),
    ("domain_excess", C4),
    ("measured_body_acceleration", C4),
    ("measured_wheel_acceleration", C4),
    ("measured_deflection", C4),
    ("measured_deflection_rate", C4),
    ("heave", 1),
    ("pitch", 1),
    ("roll", 1),
    ("heave_velocity", 1),
    ("pitch_rate", 1),
    ("roll_rate", 1),
    ("heave_acceleration", 1),
    ("pitch_acceleration", 1),
    ("roll_acceleration", 1),
    ("seat_acceleration", 1),
    ("weighted_seat_acceleration", 1),
    ("weighted_pitch_acceleration", 1),
    ("weighted_roll_acceleration", 1),
    ("measured_pitch_rate", 1),
    ("measured_roll_rate", 1),
    ("action_clipped", 1),
    ("time", 1),
    ("reward", 1),
    ("terms", len(TERMS)),
)
