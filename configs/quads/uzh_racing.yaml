# The UZH RPG racing quadrotor ("agilicious"), from the published parameter sets listed in
# the project's reference notes (flightmare dev/version_22 and the competition branch).
name: uzh_racing
mass: 0.752                         # kg
arm_x: 0.075                        # rotor x offset from the centre [m]
arm_y: 0.10                         # rotor y offset [m]
inertia: [0.0025, 0.0021, 0.0043]   # diag, kg m^2
thrust_min: 0.0                     # per motor [N]
thrust_max: 8.5                     # per motor [N]
motor_tau: 0.033                    # first-order motor time constant [s]
kappa: 0.022                        # yaw torque per unit thrust [Nm/N]
drag: [0.26, 0.28, 0.42]            # linear body drag force per unit body velocity [N s/m]
rate_gain: [16.6, 16.6, 5.0]        # body-rate controller P gains K: tau = J K (w_ref - w) + w x J w
max_rates: [10.0, 10.0, 4.0]        # body-rate setpoint scale for actions in [-1, 1] [rad/s]
radius: 0.15                        # collision sphere [m]
