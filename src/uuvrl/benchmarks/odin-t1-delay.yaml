# commands applied 2 periods (0.2 s) late
{name: odin-t1-delay, group: sensing, task: depth-attitude, vehicle: odin, control_delay_steps: 2}
