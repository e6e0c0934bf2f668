# grainflow_run: a job spec run end to end (the entry point of `grainflow run` and the daemon's workers).
# It joins the solver with the job specification of api/; the solver library itself does not know the spec.
add_library(grainflow_run STATIC job_runner.cpp run_loop.cpp collapse_case.cpp collapse_dem.cpp dem_case.cpp packing_cache.cpp packing_progress.cpp
            checkpoint.cpp coupled_case.cpp dam_break_case.cpp result_provenance.cpp deposit_series.cpp)
target_link_libraries(grainflow_run PUBLIC grainflow_solver grainflow_api PRIVATE grainflow_options)
