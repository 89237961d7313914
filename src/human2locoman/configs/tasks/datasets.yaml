# The paper's data table (Sec. IV, appendix): trajectories per task, mode and embodiment, for
# `h2l collect scripted --preset NAME --out DIR` (any option given on the command line wins).
# `-robot-small` / `-robot-large`: the smaller and larger robot sets of the data-size ablations.
# Images default to the quick resolution; add --full-resolution (480x1280 main, 480x640 wrist, and
# --fps 60 for the paper's rate) on a machine that can afford it.
tc-uni-human:       {task: toy_collection, mode: unimanual-right, embodiment: human,   episodes: 300}
tc-uni-robot:       {task: toy_collection, mode: unimanual-right, embodiment: locoman, episodes: 150}
tc-uni-robot-small: {task: toy_collection, mode: unimanual-right, embodiment: locoman, episodes: 20}
tc-uni-robot-large: {task: toy_collection, mode: unimanual-right, embodiment: locoman, episodes: 40}
tc-bi-human:        {task: toy_collection, mode: bimanual,        embodiment: human,   episodes: 315}
tc-bi-robot:        {task: toy_collection, mode: bimanual,        embodiment: locoman, episodes: 70}
tc-bi-robot-small:  {task: toy_collection, mode: bimanual,        embodiment: locoman, episodes: 30}
tc-bi-robot-large:  {task: toy_collection, mode: bimanual,        embodiment: locoman, episodes: 60}
so-uni-human:       {task: shoe_rack,      mode: unimanual-right, embodiment: human,   episodes: 240}
so-uni-robot:       {task: shoe_rack,      mode: unimanual-right, embodiment: locoman, episodes: 90}
so-uni-robot-small: {task: shoe_rack,      mode: unimanual-right, embodiment: locoman, episodes: 40}
so-uni-robot-large: {task: shoe_rack,      mode: unimanual-right, embodiment: locoman, episodes: 80}
so-bi-human:        {task: shoe_rack,      mode: bimanual,        embodiment: human,   episodes: 200}
so-bi-robot:        {task: shoe_rack,      mode: bimanual,        embodiment: locoman, episodes: 92}
so-bi-robot-small:  {task: shoe_rack,      mode: bimanual,        embodiment: locoman, episodes: 40}
scoop-uni-human:    {task: scooping,       mode: unimanual-right, embodiment: human,   episodes: 340}
scoop-uni-robot:    {task: scooping,       mode: unimanual-right, embodiment: locoman, episodes: 66}
scoop-uni-robot-small: {task: scooping,    mode: unimanual-right, embodiment: locoman, episodes: 30}
scoop-uni-robot-large: {task: scooping,    mode: unimanual-right, embodiment: locoman, episodes: 60}
pour-bi-human:      {task: pouring,        mode: bimanual,        embodiment: human,   episodes: 210}
pour-bi-robot:      {task: pouring,        mode: bimanual,        embodiment: locoman, episodes: 64}
pour-bi-robot-small: {task: pouring,       mode: bimanual,        embodiment: locoman, episodes: 30}
pour-bi-robot-large: {task: pouring,       mode: bimanual,        embodiment: locoman, episodes: 60}
