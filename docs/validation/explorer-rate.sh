#!/bin/sh
# The optimizer's rate in the explorer with and without the background front validation (`v`):
# relay-6uav with a slow schedule (cooling 0.995) in an 80x24 tmux session; the status line's
# eval/s read every 2 s, 8 times without and 8 times with a validation running, 4 rounds.
# Run from the repository root after `cargo build --release`; prints "off|on | status line".
B=${B:-./target/release/coopnav}
S=coopnav-rate
SCENARIO=$(mktemp --suffix=.toml)
sed 's/^inner_iterations = 80/inner_iterations = 80\ncooling = 0.995/' scenarios/relay-6uav.toml > "$SCENARIO"
tmux kill-session -t $S 2>/dev/null
tmux new-session -d -s $S -x 80 -y 24 "$B tui --scenario $SCENARIO --seed 3"
sleep 20
sample() { # phase
  for i in 1 2 3 4 5 6 7 8; do
    sleep 2
    echo "$1 | $(tmux capture-pane -p -t $S | grep 'eval/s')"
  done
}
for round in 1 2 3 4; do
  sample off
  tmux send-keys -t $S v   # start a validation of the front
  sleep 1
  sample on
  tmux send-keys -t $S v   # cancel it
  sleep 1
done
tmux send-keys -t $S q
sleep 1
rm -f "$SCENARIO"
