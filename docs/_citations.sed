# Citations of the documents the repository does not ship (DESIGN §…, FIELD-NOTES) →
# the pages of docs/ that replace them. Apply from the repository root, e.g.
#
#   grep -rlE 'DESIGN|FIELD-NOTES' src tests notebooks README.md data benchmarks \
#       | xargs sed -i -E -f docs/_citations.sed
#
# (GNU sed, extended regular expressions.) Rules run in order: the specific ones, which
# match a whole phrase or a line's context, come before the generic ones, which map a bare
# section number to its page. docs/_citations.md explains each mapping; tests/test_docs.py
# checks that after these rules no citation is left in the repository and that every
# docs/...md#anchor they produce exists.
#
# Generated files change together with their generators, so that the byte-for-byte checks
# of `pamident synth` keep passing: data/passive_forces.csv line 4 comes from
# src/pamident/identification/passive.py (both rules below), data/pam_forces.truth.json from
# src/pamident/muscle/synthetic.py.

# -- phrases that need rewording, not just a new address --------------------------------
s/DESIGN §3\.3's reading,/the reading of docs\/model\/muscle.md#reconstruction,/g
s/pamident uses DESIGN §3\.1's forms,/pamident uses the forms of docs\/model\/equation-of-motion.md#passive-forces,/g
s/both files agree with the$/both files agree with the table of/
s/^DESIGN table row by row/docs\/model\/excitation.md#iso-7096-classes row by row/
s/sections with DESIGN's Q values/sections with the Q values of docs\/model\/excitation.md#iso-7096-classes/g
s/\(FIELD-NOTES "Spectra"\)/(docs\/model\/excitation.md#synthesis)/g
s/\(FIELD-NOTES: EM3 11\.7 mm rms/(docs\/model\/excitation.md#platform-stroke: EM3 11.7 mm rms/g
s/the seat of DESIGN\\n",$/the seat of\\n",/
s/"§3\.1, the muscle identified in notebook 02/"docs\/model\/equation-of-motion.md, the muscle identified in notebook 02/
s/friction of the mechanism; DESIGN$/friction of the mechanism;/
s/^§3\.1, :mod:`pamident\.seat\.passive`\)/docs\/model\/equation-of-motion.md#passive-forces, :mod:`pamident.seat.passive`)/
s/\(= -F_p of DESIGN 3\.1\)/(= -F_p of docs\/model\/equation-of-motion.md#passive-forces)/g
s/\(DESIGN 3\.3 item 1\)/(docs\/model\/muscle.md#orientation)/g
s/hysteresis and load-cell noise \(DESIGN 5\.1\)\./hysteresis and load-cell noise (docs\/formats.md#pam-forces-csv)./g
s/force tests \(DESIGN \\u00a75\.1\):/force tests (docs\/formats.md#pam-forces-csv):/g
s/\(DESIGN §1, §3\.3\)/(docs\/departures.md#synthetic-data, docs\/model\/muscle.md)/g
s/Welch resolution \[Hz\] \(DESIGN §3\.6\)/Welch resolution [Hz] (docs\/model\/analysis.md#welch-psd)/g
s/DESIGN §3\.6 defaults/docs\/model\/analysis.md#welch-psd defaults/g
s/as reconstructed in DESIGN §3\.3/as reconstructed in docs\/model\/muscle.md#reconstruction/g
s/the documented defaults of DESIGN §3\.4/the documented defaults of docs\/model\/controllers.md#assumptions/g
s/\(DESIGN §3\.3 item 2: the pair force vanishes/(docs\/model\/muscle.md#fit-error: the pair force vanishes/g
s/DESIGN §3\.3 default βm/docs\/model\/muscle.md#defaults/g
s/\(DESIGN §3\.6; paper §4, "maximum power"\)/(docs\/model\/analysis.md#air-power; paper §4, "maximum power")/g
s/reported air power \[s\] \(DESIGN §3\.6\)/reported air power [s] (docs\/model\/analysis.md#air-power)/g
s/figure of merit for the air supply \(DESIGN §3\.6\)/figure of merit for the air supply (docs\/model\/analysis.md#air-power)/g
s/finest default resolution \(DESIGN §3\.6\)/finest default resolution (docs\/model\/analysis.md#welch-psd)/g
s/records of 180 s or more \(DESIGN §3\.6\)/records of 180 s or more (docs\/model\/analysis.md#welch-psd)/g
s/Q6 = 0\.91 \(DESIGN §3\.6\)/Q6 = 0.91 (docs\/model\/analysis.md#comfort-metrics)/g
s/ISO 2631-1 weightings used here \(DESIGN §3\.6\)/ISO 2631-1 weightings used here (docs\/model\/analysis.md#comfort-metrics)/g
s/\(DESIGN §3\.6, paper Fig\. 15\)/(docs\/model\/analysis.md, paper Fig. 15)/g
s/\(DESIGN §3\.6, §5\.2\)/(docs\/model\/analysis.md, docs\/cli.md#pamident-analyze)/g
s/\(DESIGN §3\.5, §5\.2\)/(docs\/model\/excitation.md, docs\/cli.md#pamident-excite)/g
s/\(DESIGN §3\.1–3\.4, §5\.2\)/(docs\/model\/equation-of-motion.md, docs\/cli.md#pamident-simulate)/g
s/\(DESIGN §3\.1–3\.4\)/(docs\/model\/equation-of-motion.md)/g
s/ISO 7096 \/ DESIGN §3\.5/ISO 7096, docs\/model\/excitation.md#iso-7096-classes/g
s/one row of the DESIGN §3\.5 table/one row of the table of docs\/model\/excitation.md#iso-7096-classes/g
s/spectral classes \(DESIGN §3\.5; values as in HVLab/spectral classes (docs\/model\/excitation.md#iso-7096-classes; values as in HVLab/g
s/as DESIGN §3\.5 and$/as docs\/model\/excitation.md#iso-7096-classes and/
s/^        DESIGN §3\.5 \(those HVLab uses\)/        docs\/model\/excitation.md#iso-7096-classes (those HVLab uses)/
s/\(DESIGN §3\.5, paper Fig\. 13\)/(docs\/model\/excitation.md, paper Fig. 13)/g
s/Eq\. 4 is the reconstruction of DESIGN §3\.3/Eq. 4 is the reconstruction of docs\/model\/muscle.md#reconstruction/g
s/through the reconstructed Eq\. 4 \(DESIGN §3\.3\)/through the reconstructed Eq. 4 (docs\/model\/muscle.md#reconstruction)/g
s/the documented defaults of DESIGN §3\.1/the documented defaults of docs\/model\/equation-of-motion.md#passive-forces/g
s/shipped synthetic seat of DESIGN §3\.1/shipped synthetic seat of docs\/model\/equation-of-motion.md#default-seat/g
s/\(DESIGN §3\.1 defaults when omitted\)/(docs\/model\/equation-of-motion.md#default-seat defaults when omitted)/g
s/paper Eq\. 1, DESIGN §3\.1\)/paper Eq. 1, docs\/model\/equation-of-motion.md)/g
s/\(DESIGN §5\.1 naming\)/(docs\/formats.md#passive-forces-csv naming)/g
s/the muscle data of DESIGN §5\.1/the muscle data of docs\/formats.md#pam-forces-csv/g
s/the time series of DESIGN §5\.1/the time series of docs\/formats.md#time-series/g
s/^DESIGN §5\.1\.$/docs\/formats.md#time-series./
s/Time series of a simulation \(DESIGN §5\.1\)/Time series of a simulation (docs\/formats.md#time-series)/g
s/Recorded or simulated time series \(DESIGN §5\.1\)/Recorded or simulated time series (docs\/formats.md#time-series)/g
s/comment header \(DESIGN §5\.1\)/comment header (docs\/formats.md#commented-csv)/g
s/the muscle force tests of DESIGN §5\.1/the muscle force tests of docs\/formats.md#pam-forces-csv/g
s/force table \(DESIGN §5\.1 pam_forces:/force table (docs\/formats.md#pam-forces-csv:/g
s/DESIGN §5\.1 convention:/docs\/formats.md#pam-forces-csv convention:/g
s/load-cell convention of DESIGN §5\.1/load-cell convention of docs\/formats.md#pam-forces-csv/g
s/\(DESIGN §5\.1\): equal-pressure/(docs\/formats.md#pam-forces-csv): equal-pressure/g
s/in the layout of DESIGN §5\.1/in the layout of docs\/formats.md#pam-forces-csv/g
s/muscles \(DESIGN §5\.1\), 1616 rows/muscles (docs\/formats.md#pam-forces-csv), 1616 rows/g
s/onto the columns of DESIGN §5\.1/onto the columns of docs\/formats.md/g
s/\(DESIGN §5\.1\)/(docs\/formats.md#pam-forces-csv)/g
s/\(CSV, MAT, TDMS or LVM; DESIGN §5\.1\)/(CSV, MAT, TDMS or LVM; docs\/formats.md#pam-forces-csv)/g
s/`fit\.json` \(DESIGN §5\.2\)/`fit.json` (docs\/cli.md#pamident-fit)/g
s/fit` \(DESIGN §5\.2\): exit codes/fit` (docs\/cli.md#pamident-fit): exit codes/g
s/JSON contract \(DESIGN §5\.2\)/JSON contract (docs\/cli.md#pamident-analyze)/g
s/keys of DESIGN §5\.2 and/keys of docs\/cli.md#pamident-analyze and/g
s/the JSON contract of DESIGN §5\.2/the JSON contract of docs\/cli.md#pamident-fit/g
s/The JSON of ``pamident fit --json`` \(DESIGN §5\.2\)/The JSON of ``pamident fit --json`` (docs\/cli.md#pamident-fit)/g
s/writes the JSON of DESIGN §5\.2/writes the JSON of docs\/cli.md#pamident-fit/g
s/from force tests \(DESIGN §5\.2\)/from force tests (docs\/cli.md#pamident-fit)/g
s/JSON units, see DESIGN §5\.2/JSON units, see docs\/cli.md#pamident-fit/g
s/the JSON of `pamident fit`, DESIGN §5\.2/the JSON of `pamident fit`, docs\/cli.md#pamident-fit/g
s/``pamident analyze`` reports on one record \(DESIGN §5\.2\)/``pamident analyze`` reports on one record (docs\/cli.md#pamident-analyze)/g
s/``analyze --json`` document \(DESIGN §5\.2,/``analyze --json`` document (docs\/cli.md#pamident-analyze,/g
s/the HTML report \(DESIGN §5\.2\)/the HTML report (docs\/cli.md#pamident-report)/g
s/command line \(DESIGN §5\.2\)/command line (docs\/cli.md)/g
s/running \(DESIGN §5\.2\)/running (docs\/cli.md#behaviour-common-to-every-command)/g
s/\(DESIGN §3\.2\)/(docs\/model\/control-law.md)/g

# -- generic: a section (and item) to its page -------------------------------------------
s/^        DESIGN §3\.3\) and the rms error/        docs\/model\/muscle.md#fit-error) and the rms error/
s/DESIGN §3\.3 item 1/docs\/model\/muscle.md#orientation/g
s/DESIGN §3\.3 item 2/docs\/model\/muscle.md#identifiability/g
s/DESIGN §3\.3 item 3/docs\/model\/valves.md#set-level/g
s/DESIGN §3\.1/docs\/model\/equation-of-motion.md/g
s/DESIGN §3\.2/docs\/model\/control-law.md/g
s/DESIGN §3\.3/docs\/model\/muscle.md/g
s/DESIGN §3\.4/docs\/model\/controllers.md/g
s/DESIGN §3\.5/docs\/model\/excitation.md/g
s/DESIGN §3\.6/docs\/model\/analysis.md/g
s/DESIGN §3\.7/docs\/model\/paper-statements.md/g
s/DESIGN §5\.1/docs\/formats.md/g
s/DESIGN §5\.2/docs\/cli.md/g
s/DESIGN §2/docs\/conventions.md/g
s/DESIGN §4/docs\/architecture.md/g
