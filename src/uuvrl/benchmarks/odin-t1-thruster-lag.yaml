# thrusters follow the command with a 0.3 s lag
{name: odin-t1-thruster-lag, group: sensing, task: depth-attitude, vehicle: odin,
  thruster_lag_s: 0.3}
