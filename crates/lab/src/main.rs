//! helplab: the HELP laboratory's command line (DESIGN section 6).
//!
//! A thin binary in ripgrep's manner: `cli` says what the user typed, `commands` does it with the
//! library crates, `runner`, `report` and `plot` run and present experiments. Errors print one
//! line on stderr; bad input exits with status 2, other failures with 1.

mod bad_input;
mod cli;
mod commands;
mod confidence;
mod config;
mod domains;
mod files;
mod findings;
mod format;
mod learners;
mod plot;
mod registry;
mod report;
mod runner;
mod sequential;
mod serve;
mod shard;
mod stats;
mod store;
mod studies;
#[cfg(test)]
mod tidy;

use clap::Parser;
use cli::{Cli, Command, GmmCommand, LfdCommand, SessionsCommand};
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(error) => {
            use clap::error::ErrorKind;
            if matches!(
                error.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                error.exit();
            }
            // One line, as every other error: clap's first line, and where to look for more.
            let rendered = error.to_string();
            let first = rendered.lines().next().unwrap_or("error: bad arguments");
            eprintln!("{first} (helplab --help shows the usage)");
            return ExitCode::from(2);
        }
    };
    let result = match &cli.command {
        Command::List => commands::list(),
        Command::Show { name } => commands::show(name),
        Command::Run(args) => commands::run(args),
        Command::Reproduce(args) => commands::reproduce(args),
        Command::Merge(args) => commands::merge(args),
        Command::Solve { domain, gamma, json } => commands::solve(domain, *gamma, *json),
        Command::ExportMdp { domain, out } => commands::export_mdp(domain, out.as_deref()),
        Command::Serve(args) => serve_command(args),
        Command::Sessions(SessionsCommand::List { db, json }) => commands::sessions::list(db, *json),
        Command::Sessions(SessionsCommand::Export { id, db, format, out }) => {
            commands::sessions::export(db, *id, format, out.as_deref())
        }
        Command::Sessions(SessionsCommand::Replay { id, db }) => commands::sessions::replay(db, *id),
        Command::Sessions(SessionsCommand::RotateToken { db }) => commands::sessions::rotate_token(db),
        Command::Sessions(SessionsCommand::Aggregate { db, out }) => commands::sessions::aggregate(db, out.as_deref()),
        Command::Sessions(SessionsCommand::Delete { id, db }) => commands::sessions::delete(db, *id),
        Command::Sessions(SessionsCommand::Backup { db, out }) => commands::sessions::backup(db, out),
        Command::Sessions(SessionsCommand::ExportStudy { db, out }) => commands::sessions::export_study(db, out),
        Command::Study(c) => commands::sessions::set_study_state(c),
        Command::Gmm(GmmCommand::Fit {
            data,
            k,
            max_iter,
            tol,
            restarts,
            reg_covar,
            covariance_type,
            seed,
            out,
            json,
        }) => {
            let options = commands::lfd::GmmFitOptions {
                k: *k,
                max_iter: *max_iter,
                tol: *tol,
                restarts: *restarts,
                reg_covar: *reg_covar,
                covariance_type: *covariance_type,
                seed: *seed,
            };
            commands::lfd::gmm_fit(data, &options, out.as_deref(), *json)
        }
        Command::Lfd(LfdCommand::Learn { demos, out, components, alignment, key_points, isotropic_prior, model }) => {
            commands::lfd::lfd_learn(
                demos,
                out,
                *components,
                *alignment,
                *key_points,
                *isotropic_prior,
                model.unwrap_or_default(),
            )
        }
        Command::Lfd(LfdCommand::Reproduce { model, objects, start, out }) => {
            commands::lfd::lfd_reproduce(model, objects, start.as_deref(), out.as_deref())
        }
        Command::Gmr(args) => commands::lfd::gmr(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            if bad_input::is_bad_input(&error) {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}

/// `helplab serve`: reads the study file, then runs the studio until Ctrl-C.
fn serve_command(args: &cli::ServeArgs) -> anyhow::Result<()> {
    let study = match &args.study {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| bad_input::bad_input(format!("cannot read the study file {}: {e}", path.display())))?;
            serve::study::StudyFile::parse(&text)?
        }
        None => serve::study::StudyFile::built_in(),
    };
    let mut study = study;
    if let Some(path) = &args.base_path {
        study.server.base_path = serve::study::check_base_path(path)?;
    }
    serve::serve(&serve::ServeOptions {
        addr: args.addr,
        db: args.db.clone(),
        study,
        researcher_token: None,
        token_file: args.token_file.clone(),
    })
}
