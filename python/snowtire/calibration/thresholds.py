"""THE one place for the decision thresholds of :func:`snowtire.diagnose`
(docs/discrepancy.md, "Decision rules").  Tests use these defaults; a user may
override any of them through ``DiagnosisConfig``.

Each value states why it is what it is.
"""

#: false-discovery rate of the screen across the mechanism catalogue
#: (Benjamini-Hochberg step-up on the one-sided score p-values)
FDR = 0.05

#: identifiability index iota = |s~|_W / |s|_W below which a mechanism's
#: fingerprint is (almost) a re-tuning of the baseline parameters: not credited.
#: 0.05: less than 5 % of the fingerprint's norm is new information
MIN_IDENTIFIABILITY = 0.05

#: held-out acceptance: gain > GAIN_SIGMAS x its standard error (paired
#: per-experiment differences; the issue's rule "twice that standard error")
GAIN_SIGMAS = 2.0

#: the fitted effect must exceed this many standard errors (away from zero)
EFFECT_SIGMAS = 2.0

#: two significant mechanisms whose orthogonalised fingerprints have a cosine
#: above this cannot be told apart by the data (DISCREPANCY.md: "~0.9")
AMBIGUITY_COSINE = 0.9

#: global goodness of fit, an equivalence test: "no discrepancy" needs the
#: reduced chi-square (whitened by the noise model) at most 1 + this, i.e. the
#: lack of fit adds at most 25 % to the noise variance (an RMS lack of fit
#: of at most half the noise)
GOF_TOLERANCE = 0.25

#: weak Gaussian prior on every parameter a diagnosis fits, in its [0, 1]
#: coordinate (its physical range; log range for E): centred on the fit's
#: start, sd = 1 / PRIOR_WEIGHT ranges.  It costs at most 1 in chi-square
#: across a whole range, nothing against the data's information on an
#: identified parameter, but it settles the directions the data leave flat
#: (Poisson ratio and dilatancy without volumetric data; phi against c at one
#: confining pressure) at the nearest point instead of wherever round-off
#: leaves them.  Without it, a 1e-10 change in the driver's arithmetic moved
#: the fitted dilatancy of one single-pressure dataset from 1 to 21 deg and its
#: held-out gain from 0.65 to 0.56.  The held-out refits (linearised) use the
#: same ridge.
PRIOR_WEIGHT = 1.0

#: the emulator route (plate/tire data: tens of points) adds a significance
#: condition to the GOF: with nu dof the reduced chi-square scatters by
#: sqrt(2 / nu) (0.27 at nu = 28) even for a perfect model, more than the
#: tolerance, so a lack of fit is claimed there only when the chi-square test
#: also rejects at this level
GOF_MIN_P = 0.01

#: the emulator route: "no discrepancy" also needs RMS emulator sd / RMS
#: measurement sd at the data at most this.  A vaguer emulator makes every
#: model look consistent, and the outcome is then "inconclusive".  2: the
#: test then still resolves a lack of fit of sqrt(1 + 2^2) = 2.2 noise sd;
#: the tests' 70-run stand-in emulator sits at 0.8-1.1, a 10-run drive
#: design at about 3
EMULATOR_SD_RATIO = 2.0

#: at most this many mechanisms are accepted (forward selection rounds)
MAX_CAUSES = 3

#: power used to report the smallest detectable effect of an inconclusive
#: design: one-sided test at FDR / n_mechanisms, 80 % power
DETECTABLE_POWER = 0.8

#: the fingerprint step, as a fraction of the top of each effect parameter's
#: physical range (forward difference from 0; the responses are linear there)
FINGERPRINT_STEP = 0.02

#: relative distance below which two curves count as exact copies (a
#: duplicated record is not a replicate; it is counted once)
DUPLICATE_RTOL = 1e-12
