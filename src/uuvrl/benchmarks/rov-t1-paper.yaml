# the paper's start and target
{name: rov-t1-paper, group: nominal, task: depth-attitude, vehicle: bluerov2-heavy}
