#!/usr/bin/env bash
# Bad input stops ballast_dem with a non-zero exit code AND a message that names the offending
# option, file, line or value; a valid tiny run exits 0 (positive control).
#
#   bash test_bad_input.sh <path/to/ballast_dem> [work_dir]
#
# Every case runs in a fresh folder under work_dir (default: a mktemp folder), under
# `mpirun -np 1`, and a few also under `mpirun -np 2 --oversubscribe`. A failing 2-rank case takes
# about 11 s: PETSc's default error handler (PetscTraceBackErrorHandler) lets rank 0 print and makes
# every other rank sleep 10 s before exit(0).
set -u

. "$(dirname "$0")/common.sh"
PY=${DEM_H5PY_PYTHON:-/usr/bin/python3}
DATA=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/data  # input files shared with fuzz_inputs.py

PASS=0
FAIL=0
CASE_NO=0

# A small scene: box of 10 x 10 x 10 cm, 50 steps, nothing written but what a case asks for.
COMMON=(-box_lo -0.05,-0.05,0 -box_hi 0.05,0.05,0.1 -time_steps 50 -output_snapshots false -checkpoint_at_end false)

# Fresh case folder in CASE_DIR.
new_case_dir() {
  CASE_NO=$((CASE_NO + 1))
  CASE_DIR="$WORK/case$(printf %02d $CASE_NO)_$1"
  rm -rf "$CASE_DIR"
  mkdir -p "$CASE_DIR"
}

# run_case <name> <np> <expect: fail|fail1|ok> <ERE pattern or ''> <files-setup-function> -- <ballast_dem args...>
# (fail: any non-zero exit code; fail1: exactly 1, the clean error exit)
# The setup function runs in the case folder to write its input files.
run_case() {
  local name=$1 np=$2 expect=$3 pattern=$4 setup=$5
  shift 5
  [[ "$1" == "--" ]] && shift
  new_case_dir "${name}_np${np}"
  local dir=$CASE_DIR
  local extra=()
  # One rank: once it has exited there is nothing left to kill, so skip Open MPI's 1 s wait before
  # SIGKILL that follows a non-zero exit (about 2 s per failing case). With 2 ranks keep the default,
  # so that no rank is killed before rank 0 has printed the message.
  if [[ "$np" -gt 1 ]]; then extra=(--oversubscribe); else extra=(--mca odls_base_sigkill_timeout 0); fi
  (cd "$dir" && $setup)
  local rc t0=$SECONDS
  (cd "$dir" && timeout 120 "$MPIRUN" -np "$np" "${extra[@]}" "$BIN" "${COMMON[@]}" -output_dir "$dir/out" "$@" \
       >"$dir/output.txt" 2>&1)
  rc=$?
  local why=""
  if [[ "$expect" == fail ]]; then
    if [[ $rc -eq 0 ]]; then why="exit code 0, expected non-zero"; fi
    if [[ $rc -eq 124 ]]; then why="timed out (hang?)"; fi
  elif [[ "$expect" == fail1 ]]; then  # the clean error exit, not an abort or a signal
    if [[ $rc -ne 1 ]]; then why="exit code $rc, expected 1"; fi
  else
    if [[ $rc -ne 0 ]]; then why="exit code $rc, expected 0"; fi
  fi
  if [[ -n "$pattern" ]] && ! grep -Eq -- "$pattern" "$dir/output.txt"; then
    why="${why:+$why; }output lacks /$pattern/"
  fi
  if [[ -z "$why" ]]; then
    PASS=$((PASS + 1))
    echo "PASS $name (np $np, rc $rc, $((SECONDS - t0)) s)"
  else
    FAIL=$((FAIL + 1))
    echo "FAIL $name (np $np, rc $rc): $why"
    echo "---- output of $name (np $np), last 15 lines ----"
    grep -v "Configure options" "$dir/output.txt" | tail -n 15 | sed 's/^/    /'
    echo "----"
  fi
}

# ---- input files -------------------------------------------------------------------------------
setup_none() { :; }
setup_huge() { echo "0 0 0.05 1.0" >huge.txt; }
# A valid run's final checkpoint, for the restart cases.
setup_checkpoint() {
  setup_valid
  "$MPIRUN" -np 1 "$BIN" "${COMMON[@]}" -input_file valid.txt -output_dir ck_run -checkpoint_at_end true -checkpoint_file ck.h5 \
    >ck_run.log 2>&1
}
# The same valid run with its snapshot at the end.
setup_checkpoint_and_snapshot() {
  setup_valid
  "$MPIRUN" -np 1 "$BIN" "${COMMON[@]}" -input_file valid.txt -output_dir ck_run -output_snapshots true -checkpoint_at_end false \
    >ck_run.log 2>&1
}
setup_foreign_hdf5() { "${DEM_H5PY_PYTHON:-/usr/bin/python3}" -c "import h5py; h5py.File('foreign.h5', 'w').create_dataset('x', data=[1.0, 2.0])"; }
setup_options_loops() {
  echo "-options_file self.opts" >self.opts
  printf -- "-time_steps 10\n-options_file b.opts\n" >a.opts
  printf -- "# back to the first\n-options_file a.opts\n" >b.opts
}
setup_valid() {
  cat >valid.txt <<'EOF'
# x y z r
-0.02 -0.02 0.02 0.01
 0.02 -0.02 0.02 0.01
-0.02  0.02 0.02 0.01
 0.02  0.02 0.02 0.01
-0.02 -0.02 0.05 0.01
 0.02 -0.02 0.05 0.01
-0.02  0.02 0.05 0.01
 0.02  0.02 0.05 0.01
EOF
}
setup_neg_radius() {
  printf '%s\n' '# x y z r' '0.0 0.0 0.02 0.01' '0.03 0.0 0.02 0.01' '0.0 0.03 0.02 -0.01' >neg_radius.txt
}
setup_empty() { : >empty.txt; }
setup_comments() {
  printf '%s\n' '# only comments here' '' '   # and an indented one' '' >comments.txt
}
setup_malformed() {
  printf '%s\n' '0.0 0.0 0.02 0.01' '0.03 0.0 0.02 0.01' '0.0 0.03 abc 0.01' '0.03 0.03 0.02 0.01' >malformed.txt
}
setup_dup_ids() {
  printf '%s\n' '# id x y z r' '1 -0.02 0.0 0.02 0.01' '2 0.02 0.0 0.02 0.01' '3 0.0 0.03 0.02 0.01' \
    '2 0.0 -0.03 0.02 0.01' >dup_ids.txt
}
setup_runaway() {
  # x y z r vx vy vz: body 3 (third data line) flies off at 250 m/s along +x.
  printf '%s\n' '# x y z r vx vy vz' '-0.02 0.0 0.05 0.005 0 0 0' '0.0 -0.02 0.05 0.005 0 0 0' \
    '0.0 0.0 0.05 0.005 250 0 0' >runaway.txt
}
setup_overlap() {
  # Two spheres overlapping by 5 mm.
  printf '%s\n' '0.0 0.0 0.05 0.01' '0.015 0.0 0.05 0.01' >overlap.txt
}

setup_coincident() {
  # Two spheres 1 mm apart at radius 10 mm: nearly coincident.
  printf '%s\n' '0.0 0.0 0.05 0.01' '0.001 0.0 0.05 0.01' >near.txt
}

setup_nan_checkpoint() {
  # A valid run's checkpoint with a NaN in body 3's velocity.
  setup_valid
  "$MPIRUN" -np 1 --mca odls_base_sigkill_timeout 0 "$BIN" "${COMMON[@]}" -input_file valid.txt -output_dir ck -checkpoint_file nan.h5 \
    -checkpoint_at_end true >ck.log 2>&1
  "$PY" -c "import h5py, numpy as np
f = h5py.File('nan.h5', 'r+'); v = f['bodies/velocity'][...]; k = list(f['bodies/gid'][...]).index(3); v[k, 1] = np.nan
f['bodies/velocity'][...] = v"
}

setup_bonded_pair() {
  # Two spheres 0.2 mm apart, to be bonded (BB-N, K_n = 1.04e6 N/m: dt_c = 2 sqrt(m*/K_n) = 1.46e-4 s).
  printf '%s\n' '# x y z r vx vy vz' '-0.0101 0.0 0.05 0.01 -0.001 0 0' '0.0101 0.0 0.05 0.01 0.001 0 0' >pair.txt
}
setup_torn() {
  # id x y z r vx vy vz: two spheres 0.1 mm apart flying apart at 5 m/s each, on two ranks.
  printf '%s\n' '# id x y z r vx vy vz' '1 -0.01005 0.0 0.05 0.01 -5 0 0' '2 0.01005 0.0 0.05 0.01 5 0 0' >torn.txt
}

# Stone files (-input_stones, docs/stones.md) over one hand-written two-pebble template.
write_stone_template() { cp "$DATA/pair.tmpl" pair.tmpl; }
stone_file() {  # stone_file <name> <stone lines...>: header naming pair.tmpl, then the lines
  local name=$1
  shift
  write_stone_template
  { printf '%s\n' 'ballastdem-stones 1' 'template pair.tmpl' 'density 2650' "stones $#"; printf '%s\n' "$@"; } >"$name"
}
setup_stones_valid() { stone_file stones.txt '1 0 0.03 0 0 0.03 1 0 0 0' '2 0 0.03 0 0 0.07 0.7071067811865476 0 0.7071067811865476 0'; }
setup_stones_tagged() { stone_file stones.txt '1 0 0.03 0 0 0.03 1 0 0 0 4' '2 0 0.03 0 0 0.07 0.7071067811865476 0 0.7071067811865476 0 3'; }
setup_stones_tag_mixed() { stone_file stones.txt '1 0 0.03 0 0 0.03 1 0 0 0 4' '2 0 0.03 0 0 0.07 1 0 0 0'; }
setup_stones_version() { write_stone_template; printf '%s\n' 'ballastdem-stones 2' >stones.txt; }
setup_stones_template_index() { stone_file stones.txt '1 0 0.03 0 0 0.03 1 0 0 0' '2 3 0.03 0 0 0.07 1 0 0 0'; }
setup_stones_quaternion() { stone_file stones.txt '1 0 0.03 0 0 0.03 1 0 0 0' '2 0 0.03 0 0 0.07 1 1 0 0'; }
setup_stones_sieve() { stone_file stones.txt '1 0 -0.03 0 0 0.03 1 0 0 0'; }
setup_stones_count() {
  write_stone_template
  printf '%s\n' 'ballastdem-stones 1' 'template pair.tmpl' 'density 2650' 'stones 3' '1 0 0.03 0 0 0.03 1 0 0 0' >stones.txt
}
setup_stones_missing_template() {
  printf '%s\n' 'ballastdem-stones 1' 'template nowhere.tmpl' 'density 2650' 'stones 1' '1 0 0.03 0 0 0.03 1 0 0 0' >stones.txt
}

echo "ballast_dem: $BIN"
echo "work folder: $WORK"

touch "$WORK/afile"  # a file where -output_dir expects a folder (case output_dir_is_a_file)
for np in 1 2; do
  # The positive control: a valid tiny run exits 0 and reports its 50 steps.
  run_case valid_run "$np" ok 'done: 50 steps' setup_valid -- -input_file valid.txt

  # Stone files: a valid two-stone clump scene runs; each defect names the file, the line and the value.
  run_case stones_valid "$np" ok 'done: 50 steps' setup_stones_valid -- -input_stones stones.txt
  # A tag column (the last): -fix_tags selects by it; every line has one or none.
  run_case stones_tagged "$np" ok 'run: bodies fixed 1, moved 0, loaded 0' setup_stones_tagged -- -input_stones stones.txt -fix_tags 3
  run_case stones_tag_mixed "$np" fail "(stones\.txt:6: malformed stone line .*every line alike|mixes stone lines of 1[01] and 1[01] values)" setup_stones_tag_mixed -- \
    -input_stones stones.txt
  run_case stones_version "$np" fail "stones\.txt:1: expected 'ballastdem-stones 1', found 'ballastdem-stones 2'" \
    setup_stones_version -- -input_stones stones.txt
  run_case stones_template_index "$np" fail 'stones\.txt:6: template 3 is not one of the 1 templates' \
    setup_stones_template_index -- -input_stones stones.txt
  run_case stones_quaternion "$np" fail 'stones\.txt:6: quaternion \(qw qx qy qz\) must be unit within 1e-6, its norm is 1\.414' \
    setup_stones_quaternion -- -input_stones stones.txt
  run_case stones_sieve "$np" fail 'stones\.txt:5: sieve size must be positive' setup_stones_sieve -- -input_stones stones.txt
  run_case stones_count "$np" fail "'stones\.txt' announces 3 stones but has 1 stone lines" setup_stones_count -- \
    -input_stones stones.txt
  run_case stones_missing_template "$np" fail "Option -input_stones 'stones\.txt': .*nowhere\.tmpl" \
    setup_stones_missing_template -- -input_stones stones.txt
  run_case stones_and_file "$np" fail 'input_stones' setup_stones_valid -- -input_stones stones.txt -input_file stones.txt

  # -options_markdown writes the option reference and stops before any simulation; a file that
  # exists without generated markers is refused, not overwritten.
  run_case options_markdown "$np" ok 'options reference: [0-9]+ options in [0-9]+ sections written to reference\.md' setup_none -- \
    -options_markdown reference.md
  run_case options_markdown_no_markers "$np" fail "Option -options_markdown 'valid\.txt' exists but has no generated blocks" setup_valid -- \
    -options_markdown valid.txt

  # Options files that include themselves (directly, or through each other) are refused before
  # PETSc reads them (PETSc's reader recursed until signal 11), naming the loop.
  run_case options_file_includes_itself "$np" fail "options file 'self\.opts' includes itself: 'self\.opts' -> 'self\.opts'" \
    setup_options_loops -- -options_file self.opts
  run_case options_files_include_each_other "$np" fail "includes itself: 'a\.opts' -> 'b\.opts' -> 'a\.opts' \(line 2 of 'b\.opts'\)" \
    setup_options_loops -- -options_file a.opts
  # Folders that a run writes into but does not create are checked at start-up, before step 1.
  run_case final_dump_folder_missing "$np" fail "Option -output_final_dump 'nowhere/dump\.txt': the folder 'nowhere' does not exist" \
    setup_valid -- -input_file valid.txt -output_final_dump nowhere/dump.txt
  run_case checkpoint_folder_missing "$np" fail "Option -checkpoint_file 'nowhere/ckpt\.h5': the folder 'nowhere' does not exist" \
    setup_valid -- -input_file valid.txt -checkpoint_file nowhere/ckpt.h5
  # Bodies the box walls cannot hold: a sphere larger than the box; a restart with a smaller box.
  run_case sphere_larger_than_box "$np" fail 'Body 1 of the input is larger than the box \[-0\.05 -0\.05 0\.?\] - \[0\.05 0\.05 0\.1\]' \
    setup_huge -- -input_file huge.txt
  run_case restart_with_smaller_box "$np" fail 'Body [5-8] of the checkpoint has its centre outside the box .*a restart needs the box' \
    setup_checkpoint -- -checkpoint_restart ck.h5 -box_hi 0.05,0.05,0.04
  # A snapshot or another program's HDF5 file given as a checkpoint: named as such, with the option.
  run_case snapshot_as_checkpoint "$np" fail "Option -checkpoint_restart: 'ck_run/snap_000000050\.h5' is an HDF5 file but not a ballastdem checkpoint" \
    setup_checkpoint_and_snapshot -- -checkpoint_restart ck_run/snap_000000050.h5
  run_case foreign_hdf5_as_checkpoint "$np" fail "Option -checkpoint_restart: 'foreign\.h5' is an HDF5 file but not a ballastdem checkpoint" \
    setup_foreign_hdf5 -- -checkpoint_restart foreign.h5
  # Generator radii are checked with any input, as documented.
  run_case radius_min_negative_with_file "$np" fail 'Options -input_radius_min -1\.? / -input_radius_max 0\.005: need 0 < min <= max' \
    setup_valid -- -input_file valid.txt -input_radius_min -1

  # Misspelled option: stopped before step 1, the message names it.
  run_case misspelled_option "$np" fail 'unknown option -contact_frictoin' setup_valid -- \
    -input_file valid.txt -contact_frictoin 0.5

  # Duplicate ids in a 5-column file.
  run_case duplicate_ids "$np" fail "dup_ids\.txt' has duplicate body id 2" setup_dup_ids -- -input_file dup_ids.txt

  # Line numbers are global when the file is read in byte ranges by several ranks.
  run_case negative_radius "$np" fail 'neg_radius\.txt:4: radius must be positive.*r=-0\.01' setup_neg_radius -- \
    -input_file neg_radius.txt
  run_case malformed_line "$np" fail "malformed\.txt:3: malformed line '0\.0 0\.03 abc 0\.01'" setup_malformed -- \
    -input_file malformed.txt

  if [[ $np -gt 1 ]]; then
    # A bond (of a glue too weak to hold) torn further apart than the halo: named, with the step.
    run_case torn_bond 2 fail 'bond between bodies 1 and 2 at step [0-9]+: body [12] is owned by rank [01] but its partner is not in the halo' \
      setup_torn -- -input_file torn.txt -bond_model revised -glue_critical_size 0.0005 -bond_modulus 1e-3 \
      -contact_damping_ratio 0 -domain_partition grid -domain_grid 2,1,1 -time_gravity 0,0,0 -time_steps 6000
    continue
  fi

  # Above the critical step of a bonded pair (1.1 dt_c, forced past the refusal): the divergence is
  # detected and named, with the body and the step, long before the 5000 steps are done.
  run_case dt_above_critical_diverges 1 fail 'body [12] (has a non-finite state|left the domain) at step [0-9]+' \
    setup_bonded_pair -- -input_file pair.txt -bond_model revised -glue_critical_size 0.0005 -contact_damping_ratio 0 \
    -time_gravity 0,0,0 -time_dt 1.61e-4 -time_force_dt -time_steps 5000

  # Glue needs a bond model; a glue layer thicker than a quarter radius is refused.
  run_case glue_without_model 1 fail "Option -glue_amount 48\\.? / -glue_critical_size 0\\.? given with -bond_model none" \
    setup_valid -- -input_file valid.txt -glue_amount 48
  run_case glue_too_thick 1 fail 'critical size D = 0\.005 m, more than 0\.25 of the smallest radius 0\.01 m' \
    setup_valid -- -input_file valid.txt -bond_model revised -glue_critical_size 0.005
  run_case bond_model_unknown 1 fail 'bond_model' setup_valid -- -input_file valid.txt -bond_model glued

  run_case negative_friction 1 fail 'Option -contact_friction must be >= 0, got -0\.1' setup_valid -- \
    -input_file valid.txt -contact_friction -0.1
  run_case pebble_share_below_1 1 fail 'Option -contact_pebbles_per_stone_contact must be >= 1, got 0\.5' setup_valid -- \
    -input_file valid.txt -contact_pebbles_per_stone_contact 0.5
  run_case pebble_share_with_spheres 1 fail 'Option -contact_pebbles_per_stone_contact 2\.?: a sphere scene has one contact per body pair' \
    setup_valid -- -input_file valid.txt -contact_pebbles_per_stone_contact 2
  run_case damping_ratio_above_1 1 fail 'contact_damping_ratio.*must be in \[0, 1\], got 1\.5' setup_valid -- \
    -input_file valid.txt -contact_damping_ratio 1.5
  run_case missing_file 1 fail "Option -input_file: cannot open 'no_such_file\.txt'" setup_none -- \
    -input_file no_such_file.txt
  run_case empty_file 1 fail "Option -input_file: 'empty\.txt' is empty" setup_empty -- -input_file empty.txt
  run_case only_comments 1 fail "Option -input_file: 'comments\.txt' has no data lines" setup_comments -- \
    -input_file comments.txt
  run_case shake_without_frequency 1 fail 'Option -time_shake_until 0\.5 needs -time_shake_frequency > 0' setup_valid -- \
    -input_file valid.txt -time_shake_until 0.5 -time_shake_acceleration 0,0,10
  run_case stop_at_end_without_cycles 1 fail 'Option -train_stop_at_end needs -train_load and -train_cycles > 0 \(got 0 cycles\)' setup_valid -- \
    -input_file valid.txt -sleeper_enable -sleeper_mass 46 -train_load -train_stop_at_end
  run_case bond_at_cycles_without_train 1 fail 'Option -bond_create cycles bonds the bed when the train load.s cycles start: it needs -train_load' \
    setup_valid -- -input_file valid.txt -bond_model revised -glue_amount 48 -bond_create cycles
  run_case dt_above_critical 1 fail 'Option -time_dt 0\.01 s exceeds the critical estimate' setup_valid -- \
    -input_file valid.txt -time_dt 1e-2
  # No walls: body 3 crosses x = 0.05 after (0.05 - 0) / (250 m/s * 2e-6 s) = 100 steps: step 100 or
  # 101 (the position after the drift of step s is x0 + s v dt; the rounding decides which).
  run_case left_domain 1 fail 'body 3 left the domain at step (100|101): x = \(0\.05' setup_runaway -- \
    -input_file runaway.txt -box_walls false -time_dt 2e-6 -time_gravity 0,0,0 -time_steps 200
  # Unstable: a step of 1e200 s on a 5 mm overlap. v after the half kick is ~1e205 m/s, x = dt v
  # overflows to inf: the non-finite message (the left-the-domain one is accepted as well, with the
  # body and the step, in case the engine reports the escape first).
  # Values PETSc cannot parse, and lists of the wrong length (issue 20: they ran, or ended in an MPI
  # abort with PETSc's code): refused with the option and the value, exit 1.
  run_case integer_in_float_notation 1 fail "Option -time_steps: '1e3' is not an integer" setup_valid -- \
    -input_file valid.txt -time_steps 1e3
  run_case bool_not_a_bool 1 fail "Option -train_reset: 'maybe' is not true or false" setup_valid -- \
    -input_file valid.txt -train_reset maybe
  run_case lattice_four_values 1 fail 'Option -input_lattice 4,4,4,4: needs 3 comma-separated values, got 4' setup_none -- \
    -input_generate lattice -input_lattice 4,4,4,4
  run_case box_four_values 1 fail 'Option -box_hi 0\.05,0\.05,0\.1,5: needs 3 comma-separated values, got 4' setup_valid -- \
    -input_file valid.txt -box_hi 0.05,0.05,0.1,5
  run_case box_value_not_a_number 1 fail "Option -box_hi 0\.05,x,0\.1: value 2, 'x', is not a number" setup_valid -- \
    -input_file valid.txt -box_hi 0.05,x,0.1
  run_case sleeper_bins_three_values 1 fail 'Option -sleeper_bins 3,4,5: needs 2 comma-separated values, got 3' setup_valid -- \
    -input_file valid.txt -sleeper_bins 3,4,5
  run_case classic_modulus_negative 1 fail 'Option -bond_classic_modulus must be >= 0 \(0: the -bond_modulus\), got -1' setup_valid -- \
    -input_file valid.txt -bond_classic_modulus -1
  run_case output_dir_is_a_file 1 fail "Option -output_dir '.*/afile' is a file, not a folder" setup_valid -- \
    -input_file valid.txt -output_dir "$WORK/afile"
  # Named at input time (issue 21), not blamed on the time step or a body leaving the domain later:
  # coincident spheres, a NaN gravity, a NaN velocity inside a checkpoint.
  run_case coincident_spheres 1 fail "Input: bodies 1 and 2 overlap by 1\.9 of the smaller radius at the start .*particle file 'near\.txt'" \
    setup_coincident -- -input_file near.txt
  run_case gravity_nan 1 fail 'Option -time_gravity: value 1 is not a finite number' setup_valid -- \
    -input_file valid.txt -time_gravity nan,0,0
  run_case nan_in_checkpoint 1 fail "Option -checkpoint_restart: '.*nan\.h5' holds a non-finite velocity of body 3" setup_nan_checkpoint -- \
    -checkpoint_restart nan.h5 -time_steps 60
  run_case unstable_nan "$np" fail1 'body [12] (has a non-finite state|left the domain) at step 1\b' setup_overlap -- \
    -input_file overlap.txt -time_dt 1e200 -time_force_dt
done

# Found by the fuzz harness (regression.fuzz, issue 21): each used to end with another exit code
# (62: PETSc stopped inside PetscInitialize; 67 or 134: an MPI abort or an uncaught exception).
setup_options_syntax() {
  printf -- '-time_steps 5\n1e-5 -time_dt\n' >swapped.opts
  printf -- '-input_lattice 2, 2, 2\n' >spaced.opts
  printf -- '-time_steps 5\000 10\n' >nul.opts
}
setup_damaged_checkpoints() {
  setup_checkpoint
  "$PY" -c "import h5py, shutil
shutil.copy('ck.h5', 'grid.h5'); shutil.copy('ck.h5', 'short.h5')
with h5py.File('grid.h5', 'r+') as f: f.attrs['grid_n'] = [-1.0, 4.0, 4.0]
with h5py.File('short.h5', 'r+') as f:
    v = f['bodies/velocity'][...]; del f['bodies/velocity']; f.create_dataset('bodies/velocity', data=v[:-2])"
}
run_case options_line_starts_with_a_value 1 fail1 "'swapped\.opts' line 2: a line must start with an option name \(-name\), found '1e-5'" \
  setup_options_syntax -- -options_file swapped.opts
run_case options_list_with_spaces 1 fail1 "'spaced\.opts' line 1: '2,' after the value of -input_lattice" \
  setup_options_syntax -- -options_file spaced.opts
run_case options_nul_byte 1 fail1 "'nul\.opts' line 1: a control byte 0x00" setup_options_syntax -- -options_file nul.opts
run_case options_file_missing 1 fail1 "Option -options_file: cannot open 'nowhere\.opts': no such file" setup_none -- \
  -options_file nowhere.opts
run_case checkpoint_grid_negative 1 fail1 "Option -checkpoint_restart: 'grid\.h5': grid_n holds -1\.0+, not a block count" \
  setup_damaged_checkpoints -- -checkpoint_restart grid.h5 -time_steps 60
run_case checkpoint_dataset_short 2 fail1 "Option -checkpoint_restart: 'short\.h5': dataset bodies/velocity is 6 x 3, expected 8 x 3" \
  setup_damaged_checkpoints -- -checkpoint_restart short.h5 -time_steps 60

# An existing output folder (issue 21): a run refused during its set-up (here: glue far too thick
# for the thin-layer forms, found when the bonds form at set-up) leaves the earlier run's series as
# it was; a fresh run in the folder moves the earlier series aside (series.previous-1.csv|h5)
# instead of truncating it.
# A file only rank 0 writes cannot be written (here: its temporary name is taken by a folder): every
# rank stops with the message and exit 1, none is left waiting in a collective (the hang of
# test_clumps.np4, 2026-12-23, where two runs shared an output folder).
setup_series_blocked() { setup_valid && mkdir -p out/series.h5.tmp; }
setup_index_blocked() { setup_valid && mkdir -p out/snapshots.index.tmp; }
run_case series_h5_unwritable 2 fail1 "rank 0 could not append a series row" setup_series_blocked -- -input_file valid.txt
run_case snapshot_index_unwritable 2 fail1 "rank 0 could not write snapshots.index" setup_index_blocked -- \
  -input_file valid.txt -output_snapshots true

verdict() {
  if "${@:2}"; then PASS=$((PASS + 1)); echo "PASS $1"; else FAIL=$((FAIL + 1)); echo "FAIL $1"; fi
}
new_case_dir series_kept
d=$CASE_DIR
(cd "$d" && setup_valid)
"$MPIRUN" -np 1 "$BIN" "${COMMON[@]}" -input_file "$d/valid.txt" -output_dir "$d/out" >"$d/first.txt" 2>&1
cp "$d/out/series.csv" "$d/first.csv"
cp "$d/out/series.h5" "$d/first.h5"
"$MPIRUN" -np 1 "$BIN" "${COMMON[@]}" -input_file "$d/valid.txt" -output_dir "$d/out" -bond_model revised -glue_amount 48000 \
  -bond_create start >"$d/refused.txt" 2>&1
verdict refused_at_setup test $? -ne 0
verdict refused_run_leaves_the_series_as_it_was bash -c "cmp -s '$d/out/series.csv' '$d/first.csv' && cmp -s '$d/out/series.h5' '$d/first.h5'"
"$MPIRUN" -np 1 "$BIN" "${COMMON[@]}" -input_file "$d/valid.txt" -output_dir "$d/out" -time_steps 20 >"$d/second.txt" 2>&1
verdict fresh_run_in_the_folder_runs test $? -eq 0
verdict earlier_series_moved_aside_intact bash -c "cmp -s '$d/out/series.previous-1.csv' '$d/first.csv' && cmp -s '$d/out/series.previous-1.h5' '$d/first.h5'"
verdict new_series_is_the_new_run test "$(tail -n 1 "$d/out/series.csv" | cut -d, -f1)" = 20

# The tools answer --help with their usage on stdout and exit 0 (issue 20).
for tool in ballast_bed ballast_templates ballast_track ballast_partition; do
  verdict "${tool}_help" bash -c "'$(dirname "$BIN")/$tool' --help >'$WORK/$tool.help' 2>&1 && grep -q '^usage: $tool' '$WORK/$tool.help'"
done

echo "$PASS passed, $FAIL failed"
[[ $FAIL -eq 0 ]]
