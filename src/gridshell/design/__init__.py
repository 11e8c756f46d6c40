"""From genes to a flat grid: chromosome, layout, constraints GC1-GC7, reachability, initial
guess."""
