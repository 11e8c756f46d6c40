"""The Snakemake pipeline's library side: config to library objects, one function per job."""
