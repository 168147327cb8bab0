# Sprocket speeds as the robot's status message reports them (docs/model.md §12.3): the speed of each
# sprocket relative to the chassis at the message's rate, with noise and quantisation. The motor rpm
# channels exist when the gear ratio is given (params/ holds none for the Bunker Pro: null).
rate_hz: 50.0                                       # assumed: the AgileX status feedback rate
speed_std_rad_s: 0.01                               # assumed
resolution_rad_s: 0.0                               # 0: not quantised
motor_gear_ratio: null                              # motor revolutions per sprocket revolution (unknown)
motor_rpm_resolution: 1.0                           # the message carries integer rpm
