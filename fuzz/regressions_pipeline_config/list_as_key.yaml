format_version: 1
grid: {u: 8, v: 8, kappa: 16, lambda: 16}
? [a, b]
: 1
