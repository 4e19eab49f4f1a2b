# Fig. 1 cost microbenchmarks (paper Section 4.3): forward time of the graph
# Q-network over the `bench:` grid (N, d, k, K sweeps), centralised and
# decentralised (Algorithm 2), message counts, and the least-squares fit of
# time = a K(|V| d^2 + |E| d) + b. Logic: swarmscale.bench.cost (grid),
# swarmscale.bench.cost_fit (fits), swarmscale.aggregate.aggregate_bench (table).


from dataclasses import asdict


rule bench_cost:
    output:
        f"{RESULTS}/bench/cost.parquet",
    log:
        f"{RESULTS}/logs/bench/cost.log",
    benchmark:
        f"{RESULTS}/benchmarks/bench/cost.tsv"
    params:
        bench=asdict(STUDY.bench),  # not read by the script (it reads the typed study): a rerun trigger
    threads: 1
    script:
        "../scripts/bench_cost.py"


rule aggregate_bench:
    input:
        f"{RESULTS}/bench/cost.parquet",
    output:
        f"{RESULTS}/tables/bench.parquet",
    log:
        f"{RESULTS}/logs/aggregate/bench.log",
    threads: 1
    script:
        "../scripts/aggregate_bench.py"
