# fowt: the paper's study under its own physics and under the corrected physics, side by side.
#   snakemake -c2 --configfile config/compare.yaml
# Merged on top of config/config.yaml: both studies run its 10,000 trials on the same seeds, so
# trial i draws the same wind and wave random streams in both and every difference is paired
# (docs/studies.md; the corrected wave band and direction turn the same wave stream into another sea).
# Results: results/paper/, results/corrected/ (complete results folders), results/studies.json
# and results/comparison/ (findings.csv, summary.md, figures). To add a variant, such as the paper's
# model with one switch flipped, see docs/studies.md.
studies:
  paper:
    description: the authors' model, quirk for quirk (MODEL.md section 11)
  corrected:
    description: every documented slip fixed (docs/physics.md)
    preset: corrected
comparison:
  baseline: paper
# The corrected physics drives the rotor backwards in a few trials (a wind lull against the constant
# generator torque, docs/studies.md): those trials are excluded from both studies' comparison.
diverged_trials: exclude
