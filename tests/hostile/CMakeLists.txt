# Hostile and unlucky inputs: every case a probe found, replayed through the real CLI.
# One script per area, each sourcing lib.sh; a script is added by naming it in one of the lists
# (two lists, so the two areas' owners do not edit the same lines). Each becomes hostile_<script>.
set(hostile_env "NFBENCH=$<TARGET_FILE:nfbench>;NF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")

# Input files, JSON, numeric outputs, messages.
set(hostile_scripts_inputs json_depth special_files json_duplicates non_finite align_gaps messages stored_data outputs
                           report_text)

# Simulated server, signals, locks, exit codes, replay, SLCAN, azimuths, --listen.
set(hostile_scripts_devices run_signals run_lock run_exit_codes run_replay sim_turntable_listen sim_turntable_clients
                            secrets slcan_link jog_lock)

# Someone else's database, special and URI-looking paths, the .db whole after every exit.
set(hostile_scripts_database db_trust db_copy)

foreach(script ${hostile_scripts_inputs} ${hostile_scripts_devices} ${hostile_scripts_database})
  add_test(NAME hostile_${script} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/${script}.sh)
  # 77: a third-party tool the script checks against is missing (reported skipped, not passed).
  set_tests_properties(hostile_${script} PROPERTIES LABELS integration ENVIRONMENT "${hostile_env}"
                                                    TIMEOUT 300 SKIP_RETURN_CODE 77)
endforeach()
