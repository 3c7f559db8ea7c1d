"""Sensors as the controller reads them and the sim reports them: F/T, encoders, a lag."""
