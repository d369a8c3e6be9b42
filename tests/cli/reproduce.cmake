# tagnav reproduce: the paper runners through the CLI, on the cheapest experiments (one seed)
# so the cases stay fast; the full runs are measured in docs/performance.md.
set(reproduce_dir "${CMAKE_CURRENT_BINARY_DIR}/reproduce")

tagnav_cli_test(reproduce.help "Usage: tagnav reproduce \\[OPTIONS\\] paper" reproduce --help)
tagnav_cli_test(reproduce.list_togashi "fig5.*fig6.*fig7.*fig8.*fig9.*fig10.*table5"
                reproduce togashi --list)
tagnav_cli_test(reproduce.list_song "table1.*table2.*table3.*table4.*fig16" reproduce song --list)
# T Table V is eq. (1) evaluated: -90 dBm is 10 m, +1 dB shortens it to 8.913 m (published 8.91).
tagnav_cli_test(reproduce.togashi_table5
                "\\| -90\\.000 \\| 10\\.000 \\| 10\\.000 \\| -89\\.000 \\| 8\\.913 \\| 8\\.910 \\|.*wrote [0-9]+ files to"
                -q reproduce togashi --only table5 -n 1 -o "${reproduce_dir}/togashi_table5")
# S Table 1 on one seed, as JSON: three channels, the published STDs beside ours.
tagnav_cli_test(reproduce.song_table1_json
                "\"paper\": \"song\".*\"seeds\": \\[[^]]*7[^]]*\\].*\"laboratory\".*\"outdoor test site\".*\"tunnel\""
                -q reproduce song --only table1 --seeds 7 --json -o "${reproduce_dir}/song_table1")
tagnav_cli_fail_test(reproduce.unknown_experiment "unknown Song experiment 'fig99' \\(known: table1"
                     -q reproduce song --only fig99 -o "${reproduce_dir}/bad")
tagnav_cli_fail_test(reproduce.unknown_paper "paper: .*not in .*togashi"
                     -q reproduce smith -o "${reproduce_dir}/bad")
