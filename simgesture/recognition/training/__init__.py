"""Training: fitting the network and the baseline, calibration, enrolment, the experiment
(folds, validation, operating points) and the ablation."""
