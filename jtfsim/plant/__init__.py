"""The joint's physics: the MJCF model built from a scenario (mjcf), the actuator's maths
(actuator), and the linear model: continuous transfer functions (transfer) and the exact
sampled closed loop (sampled). Importing the package loads none of them."""
