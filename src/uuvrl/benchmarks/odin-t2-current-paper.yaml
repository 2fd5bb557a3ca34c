# the paper's 30 cos(pi t / 50) on Z
{name: odin-t2-current-paper, group: currents, task: depth-tracking, vehicle: odin,
  current: paper-task2}
