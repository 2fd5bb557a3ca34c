# commands applied one period (0.5 s) late
{name: odin-t2-delay, group: sensing, task: depth-tracking, vehicle: odin, control_delay_steps: 1}
