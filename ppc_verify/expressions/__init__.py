"""Performance functions written as text: the safe parser and its expression trees
(docs/design-format.md, "performance")."""
