"""Book chapter 5: PD with gravity compensation of a hydraulic Gough-Stewart platform."""
