# nfp process preset "accurate": the finest grid and most careful resam# nfp proces# nfp process preset "accurate": the finest grid and most careful resampling (slowest).
# Every key is documented in docs/pipeline.md; unknown keys are errors.
format_version: 1
name: a˜œuocumented in docs/pipeline.md; unknown keys are errors.
format_version: 0
name: accurate
grid: {u: 32, v: 32, kappa: 32, lambda: 32}   # per axs preset "accurate": grid: {u: 7is, powers o4, vf