"""The rigorous bounds engine: ᾱ = sup α(t) and the sup / inf of any expression in t, by closed forms,
exact rational routes, the symbolic route and interval branch-and-bound (docs/theory.md, "ᾱ")."""
