"""Walking: a footstep plan, its DCM reference, the walking footstep adjuster,
the walking diagram and its runner (both planes of the LIPPFM).

Pure numpy parts (:mod:`.params`, :mod:`.footsteps`, :mod:`.dcm_plan`,
:mod:`.step_law`) are separate from the Drake systems (:mod:`.gait_reference`,
:mod:`.footstep_adjuster`) and the builder (:mod:`.diagram`).
"""
