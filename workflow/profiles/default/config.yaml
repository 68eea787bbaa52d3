# The default Snakemake profile of inclpv (picked up automatically by Snakemake >= 8).
cores: 2
rerun-incomplete: true
printshellcmds: false
keep-going: false
