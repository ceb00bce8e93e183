# The UZH racing quadrotor with its motors capped at 6 N each (24 N in all, against 34 N): the
# thrust limit of the paper's Environment-as-Policy row (configs/experiments/eap.yaml).
extends: uzh_racing.yaml
name: uzh_racing_6n
thrust_max: 6.0                     # per motor [N]
