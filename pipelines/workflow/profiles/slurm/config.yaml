# Snakemake 7 profile: every job goes to SLURM with sbatch, sized from the rule's threads and resources.
# Use: snakemake -s pipelines/workflow/Snakefile --profile pipelines/workflow/profiles/slurm --config manifest=... out=...
# Adjust the partition/account line to your site.
cluster: "mkdir -p slurm-logs && sbatch --parsable --job-name=volmesh-{rule} --cpus-per-task={threads} --mem={resources.mem_mb} --time={resources.runtime} --output=slurm-logs/%j.out"
cluster-cancel: scancel
jobs: 100
latency-wait: 60
keep-going: true
rerun-incomplete: true
restart-times: 1
printshellcmds: true
