//! helplab: the HELP laboratory's command line (DESIGN section 6).
//!
//! A thin binary in ripgrep's manner: `cli` says what the user typed, `commands` does it with the
//! library crates, `runner`, `report` and `plot` run and present experiments. Errors print one
//! line on stderr; bad input exits with status 2, other failures with 1.

mod bad_input;
mod cli;
mod commands;
mod config;
mod domains;
mod files;
mod findings;
mod format;
mod plot;
mod registry;
mod report;
mod runner;
mod stats;
mod studies;
#[cfg(test)]
mod tidy;

use clap::Parser;
use cli::{Cli, Command, GmmCommand, LfdCommand};
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(error) => {
            use clap::error::ErrorKind;
            if matches!(
                error.kind(),
                ErrorKind::DisplayHelp | ErrorKind::DisplayVersion | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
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
        Command::Solve { domain, gamma, json } => commands::solve(domain, *gamma, *json),
        Command::ExportMdp { domain, out } => commands::export_mdp(domain, out.as_deref()),
        Command::Gmm(GmmCommand::Fit { data, k, max_iter, tol, restarts, reg_covar, seed, out, json }) => {
            let options = commands::lfd::GmmFitOptions {
                k: *k,
                max_iter: *max_iter,
                tol: *tol,
                restarts: *restarts,
                reg_covar: *reg_covar,
                seed: *seed,
            };
            commands::lfd::gmm_fit(data, &options, out.as_deref(), *json)
        }
        Command::Lfd(LfdCommand::Learn { demos, out, components, alignment }) => {
            commands::lfd::lfd_learn(demos, out, *components, *alignment)
        }
        Command::Lfd(LfdCommand::Reproduce { model, objects, start, out }) => {
            commands::lfd::lfd_reproduce(model, objects, start.as_deref(), out.as_deref())
        }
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
