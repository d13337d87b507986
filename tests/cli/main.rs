//! Whole-workflow tests of the `ashlar` binary (one test binary: linking is the slow part).

#![allow(clippy::unwrap_used)]

mod bad_input;
mod camera_models;
mod cloudcompare;
mod crash_save;
mod damage_review;
mod demo_scene;
mod e57;
mod evaluate;
mod export;
mod info;
mod input_cases;
mod laspy;
mod mask_forms;
mod scan;
mod segment_demo;
mod support;
