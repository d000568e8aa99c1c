"""The choices of a measured-trial report (:mod:`staticdyn.compare.trial`), in a module of
their own so that the command line's parser offers them without importing the report."""

#: The muscle models of the dynamic solution (and the FLV static one) a trial report takes.
TRIAL_MUSCLES = ("flv", "flv-compliant")
#: The activation dynamics it takes (``none`` would make the dynamic solution static).
TRIAL_ACTIVATIONS = ("anderson_pandy", "de_groote")
