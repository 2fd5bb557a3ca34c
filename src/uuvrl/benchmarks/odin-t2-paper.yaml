# the paper's reference (eq. 29) from 2 m
{name: odin-t2-paper, group: nominal, task: depth-tracking, vehicle: odin}
