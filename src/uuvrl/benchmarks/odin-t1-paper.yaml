# the paper's start s1 and target [5, 0, 0]
{name: odin-t1-paper, group: nominal, task: depth-attitude, vehicle: odin}
