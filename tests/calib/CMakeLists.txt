# Calibration tool tests (added with the calib library).
