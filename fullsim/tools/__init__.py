"""Command-line studies of the 3D model: speed (perf, bench), time-step error (dt_study),
run inspection (watch, gallery, underlayer). Each is `python -m fullsim.tools.NAME`."""
