# eq. 28 on Z, K, M
{name: odin-t1-current-paper, group: currents, task: depth-attitude, vehicle: odin,
  current: paper-task1}
