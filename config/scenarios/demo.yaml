# The demo (`make demo`): the hugin_dropout survey cut to 25 min, with a 12-min USBL outage
# from minute 8 to minute 20. Short enough to run every aiding mode in a few minutes here.
base: hugin_dropout
name: demo
description: 25-min lawn-mower survey, 12-min USBL outage at 8 min (make demo)
duration_s: 1500.0            # s
sensors:
  usbl:
    outages_s: [[480.0, 1200.0]]  # s
