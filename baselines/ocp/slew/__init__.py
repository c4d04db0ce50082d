"""The Minimum-Time Slew OCP (thesis Sec. 3.2, (3.4)-(3.13))."""
