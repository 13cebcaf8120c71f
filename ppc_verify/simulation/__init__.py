"""Closed-loop simulation of protocol (u1): one design at a time, large designs with compiled kernels,
seeded initial states, and many initial states batched in one integration (docs/paper-example.md,
"How the simulation works (and what it reports)", docs/falsify.md, "Batched simulation")."""
