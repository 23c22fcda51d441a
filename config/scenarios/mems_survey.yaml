# The hugin_dropout survey flown with an industrial MEMS IMU (REFERENCE.md preset: 10 deg/h,
# 0.4 deg/sqrt(h), 0.05 mg): what the product does for a cheap vehicle.
base: hugin_dropout
name: mems_survey
description: hugin_dropout with a MEMS IMU
sensors:
  imu: {grade: mems}
