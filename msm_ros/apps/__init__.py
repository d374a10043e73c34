"""Applications on the core: ``msm_paper`` (:mod:`.paper`) and ``msm_analyze`` (:mod:`.analyze`)."""
