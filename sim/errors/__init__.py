"""What stands between the car's software and the world: error profiles (``profiles``), the
source of each magnitude (``sources``), the sensors and the estimator's noise model
(``sensors``, ``gauss_markov``) and the actuators' imperfections (``actuators``)."""
