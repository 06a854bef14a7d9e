# scripts/experiment-law-vs-goal.sh --preset wide-stop-la: the wide-stop preset
# (configs/experiment/wide-stop.yaml) with LAW's candidates the waypoints farther
# than 1.0 m from the agent instead of LAW's 0.5 m (dagger.law_lookahead), for
# every LAW supervision (the goal oracle has none). LAW step's labels hang on the
# agent's exact position at 0.5 m (half of them change with a 10 cm sideways
# shift, a third of the others'); 1.0 m was chosen from the oracles' label
# statistics on val_seen before any agent trained with it, and the wide-stop
# ablation's LAW step with it alone reached 0.89 of LAW pano's SR on val_unseen
# (docs/RECIPE.md, "Why LAW step's agents stop less"). About 11 min a run on 2
# cores, ~4 h for the 21 runs.
seed: 1
dataset: {dir: set-by-the-script}
policy: {hidden: 128, text_hidden: 64, depth_size: 32, rgb_size: 32, depth_channels: 16, rgb_channels: 16, spatial_embed: 8, depth_out: 16, rgb_out: 16, glove: ../shared/data/r2r_vlnce_v1-3/embeddings.json.gz}
dagger: {iterations: 6, tf_episodes: 3000, tf_epochs: 4, update_size: 1000, epochs: 1, batch_size: 16, lr: 2.0e-3, p: 0.5, supervision: law-pano, stop_radius: 1.5, law_lookahead: 1.0}
collect: {envs: 4, max_steps: 250, threads: 1}
checkpoints: {keep: 10}
