//! `babbler`: learns the binding affordances of objects, runs a sequence, or
//! verifies a learned table, against `sim-server`s given by address or one
//! embedded in this process (still over gRPC on loopback). Parses, wires and
//! prints; the learning is in the library.

mod cli;

use std::process::ExitCode;

use anyhow::{Context, bail};
use babbler::client::Target;
use babbler::experiment::SettingsMismatch;
use clap::Parser;

use cli::args::*;
use cli::commands::*;
use cli::study::*;

fn main() -> ExitCode {
    let cli = Cli::parse();
    sim_server::server::init_logs("warn");
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.downcast_ref::<Usage>().is_some() || e.downcast_ref::<SettingsMismatch>().is_some()
            {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    if let Command::Study(StudyArgs {
        action: Some(StudyAction::Merge(m)),
        ..
    }) = &cli.command
    {
        return merge_study(m);
    }
    if !cli.global.objects.is_empty() && !cli.global.servers.is_empty() {
        bail!(Usage(
            "--objects is for the embedded server: with --server, load the file on that server (sim-server --objects FILE)".into()
        ));
    }
    // A bad file is a mistake in what was typed: exit 2, naming the field.
    let catalogue = affordance_world::load_objects_files(&cli.global.objects)
        .map_err(|e| Usage(e.to_string()))?;
    let remote = !cli.global.servers.is_empty();
    // Check what was typed before starting anything.
    cli.command.check(&catalogue, remote)?;
    let ca_cert = cli.global.ca_cert()?;
    // The embedded server, when no --server is given; it lives as long as
    // this runtime.
    let server_rt = tokio::runtime::Runtime::new().context("starting the runtime")?;
    let mut _embedded = None;
    let urls = if cli.global.servers.is_empty() {
        let config = sim_server::server::ServerConfig {
            max_sessions: 64,
            catalogue: catalogue.clone(),
            ..Default::default()
        };
        let server = sim_server::server::Loopback::start_on(&server_rt, config)
            .context("starting the embedded server")?;
        let url = server.url();
        _embedded = Some(server);
        vec![url]
    } else {
        cli.global.servers.clone()
    };
    let connections: Vec<Target> = urls
        .iter()
        .map(|url| Target {
            url: url.clone(),
            token: cli.global.token.clone(),
            ca_cert: ca_cert.clone(),
            ca_option: "--ca-cert",
        })
        .collect();
    // A remote server's objects are what it lists; the seven need no call.
    let known = |name: &str| name != "all" && catalogue.find(name).is_ok();
    let named = match &cli.command {
        Command::Learn(a) => Some(a.object.as_str()),
        Command::Run(a) => Some(a.object.as_str()),
        // The table's object, read later, may be any the server offers.
        Command::Verify(a) => Some(a.object.as_deref().unwrap_or("all")),
        Command::Predict(a) => Some(a.object.as_str()),
        Command::Map(a) => Some(a.object.as_str()),
        Command::Study(a) => a.object.as_deref(),
    };
    let catalogue = match named {
        Some(name) if remote && !known(name) => remote_catalogue(&connections)?,
        _ => catalogue,
    };
    match cli.command {
        Command::Learn(a) => learn(&connections, &catalogue, a),
        Command::Run(a) => run_sequence(&connections[0], &catalogue, a),
        Command::Verify(a) => verify(&connections[0], &catalogue, a),
        Command::Predict(a) => predict(&connections[0], &catalogue, a),
        Command::Map(a) => map(&connections[0], &catalogue, a),
        Command::Study(a) => study(&connections, &catalogue, a),
    }
}
